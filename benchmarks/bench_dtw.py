"""Speed of studylib.metrics.dtw on this machine (not a test; prints a table).

    .venv/bin/python benchmarks/bench_dtw.py [--lengths 300 1200 3000] [--repeat 3]

Measures the exact DTW (O(N·M)) and the fast approximation (radius 10) on random 1-channel
sequences of equal length: the best of ``--repeat`` wall times each. The exact DTW of two
1200-sample sequences was meant to take under a second (a former test's threshold; it moved here
because a wall-clock number depends on the machine and its load, not on the code being right).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from provenance import best_of  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=int, nargs="+", default=[300, 1200, 3000])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    from studylib.metrics import dtw

    print("| length | exact DTW (s) | fast DTW, radius 10 (s) |")
    print("|---|---|---|")
    for n in args.lengths:
        rng = np.random.default_rng(n)
        a, b = rng.standard_normal(n), rng.standard_normal(n)
        exact = best_of(args.repeat, lambda: dtw(a, b))
        fast = best_of(args.repeat, lambda: dtw(a, b, method="fast", radius=10))
        print(f"| {n} | {exact:.3f} | {fast:.3f} |")


if __name__ == "__main__":
    main()
