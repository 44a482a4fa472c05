"""What the benchmarks share: where their numbers come from (the commit they ran at and when, UTC,
for a results file) and how a time is taken (the best of a few repeats)."""

from __future__ import annotations

import datetime as dt
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def commit_and_time() -> tuple[str, str]:
    """(the checkout's HEAD, 12 hex digits; now as "YYYY-MM-DD HH:MM UTC")."""
    commit = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    return commit, dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")


def best_of(repeat: int, fn) -> float:
    """The least wall time (s) of ``repeat`` calls of ``fn()``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)
