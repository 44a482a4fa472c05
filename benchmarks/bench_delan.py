"""DeLaN training speed against a plain MLP of the same size, and seeds batched vs one by one.

Everything is timed in ONE run, the contenders taking turns (round robin, best of ``--repeats``),
so the ratios compare like with like on a shared machine.  Training goes through
:func:`studylib.trainer.train` as the studies use it (Adam, float32, one epoch of ``--samples``
random 2-DOF states, validation on 1,000 more).

- MLP: ``nn.Sequential`` [q, q', q''] (6) → 8 × 32 tanh → F (2), the same hidden size as the DeLaN.
- DeLaN: :class:`studylib.learners.DeLaNNet` 2 DOF, 8 × 32 tanh, one seed (``seeds=(0,)``).
- Seeds: 10 seeds in one :class:`DeLaNNet` (``train(..., seeds=range(10))``) against 10 one-seed
  trainings one after another (and the same for the MLP, batched by
  :class:`studylib.learners.mlp.SeedBatchedMLP`, which study 01's FNN seeds train in).

Run::

    .venv/bin/python benchmarks/bench_delan.py            # writes benchmarks/results/delan.md
    .venv/bin/python benchmarks/bench_delan.py --quick    # smaller, no file
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from studylib.learners import DeLaNNet  # noqa: E402
from studylib.learners.mlp import SeedBatchedMLP, build_mlp  # noqa: E402
from studylib.trainer import TrainConfig, set_seed, train  # noqa: E402

HIDDEN = (32,) * 8


def mlp(seed=0):
    set_seed(seed)
    return build_mlp(6, HIDDEN, 2, "tanh")


def data(n, seed=0):
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.uniform(-0.05, 0.05, (n, 2)), rng.normal(0, 0.5, (n, 2)), rng.normal(0, 8, (n, 2))], 1)
    y = np.stack([40 * X[:, 0] + 0.1 * X[:, 4], 25 * X[:, 1] + 0.03 * X[:, 5]], 1)
    return X.astype(np.float32), y.astype(np.float32)


def timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=14000, help="training samples an epoch")
    ap.add_argument("--repeats", type=int, default=3, help="rounds; the best time of each is kept")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="2,000 samples, 1 round, no results file")
    args = ap.parse_args(argv)
    if args.quick:
        args.samples, args.repeats = min(args.samples, 2000), 1
    torch.set_num_threads(args.threads)
    load_before = os.getloadavg()[0]
    X, y = data(args.samples)
    Xv, yv = data(1000, seed=1)
    seeds = tuple(range(args.seeds))
    q_scale = [20.0, 20.0]

    def cfg(bs):
        return TrainConfig(epochs=1, batch_size=bs, lr=1e-3, progress=False)

    def run_mlp(bs):
        train(mlp(), X, y, cfg(bs), Xv, yv)

    def run_delan(bs):
        train(DeLaNNet(2, HIDDEN, "tanh", (0,), q_scale=q_scale), X, y, cfg(bs), Xv, yv, seeds=(0,))

    def run_delan_batched(bs):
        train(DeLaNNet(2, HIDDEN, "tanh", seeds, q_scale=q_scale), X, y, cfg(bs), Xv, yv, seeds=seeds)

    def run_delan_serial(bs):
        for s in seeds:
            train(DeLaNNet(2, HIDDEN, "tanh", (s,), q_scale=q_scale), X, y, cfg(bs), Xv, yv, seeds=(s,))

    def run_mlp_batched(bs):
        train(SeedBatchedMLP(6, HIDDEN, 2, "tanh", seeds=seeds), X, y, cfg(bs), Xv, yv, seeds=seeds)

    def run_mlp_serial(bs):
        for s in seeds:
            train(mlp(s), X, y, cfg(bs), Xv, yv)

    contenders = {"mlp": run_mlp, "delan": run_delan, "delan_batched": run_delan_batched,
                  "delan_serial": run_delan_serial, "mlp_batched": run_mlp_batched, "mlp_serial": run_mlp_serial}
    batches = (32, 512)
    best = {(k, bs): math.inf for k in contenders for bs in batches}
    full = (X, y)
    X, y = X[:1024], y[:1024]
    for bs in batches:  # warm-up, untimed: first-call and allocator costs
        for fn in contenders.values():
            fn(bs)
    X, y = full
    for rnd in range(args.repeats):
        for bs in batches:
            for k, fn in contenders.items():
                best[k, bs] = min(best[k, bs], timed(lambda: fn(bs)))
        print(f"round {rnd + 1}/{args.repeats} done", flush=True)

    n = args.samples
    lines = [f"# DeLaN training speed (benchmarks/bench_delan.py)", "",
             f"Command: `.venv/bin/python benchmarks/bench_delan.py{''.join(' ' + a for a in (argv or sys.argv[1:]))}`  ",
             f"torch {torch.__version__}, {platform.processor() or platform.machine()}, {args.threads} thread(s); "
             f"{n:,} samples an epoch through `trainer.train` (Adam, float32, one epoch incl. validation on "
             f"1,000), best of {args.repeats} rounds with the contenders taking turns. 2 DOF, 8 × 32 tanh. "
             f"Load average {load_before:.1f} before, {os.getloadavg()[0]:.1f} after ({os.cpu_count()} cores).", "",
             "| | batch 32 | batch 512 |", "|---|---|---|"]

    def rate(k, bs, mult=1):
        return mult * n / best[k, bs]

    lines.append("| MLP (6 → 8×32 → 2), samples/s | " + " | ".join(f"{rate('mlp', b):,.0f}" for b in batches) + " |")
    lines.append("| DeLaN, one seed, samples/s | " + " | ".join(f"{rate('delan', b):,.0f}" for b in batches) + " |")
    lines.append("| DeLaN cost per sample ÷ MLP's | " + " | ".join(
        f"{best['delan', b] / best['mlp', b]:.2f}×" for b in batches) + " |")
    S = len(seeds)
    lines.append(f"| DeLaN {S} seeds one after another, s | " + " | ".join(
        f"{best['delan_serial', b]:.2f}" for b in batches) + " |")
    lines.append(f"| DeLaN {S} seeds batched, s | " + " | ".join(f"{best['delan_batched', b]:.2f}" for b in batches) + " |")
    lines.append(f"| DeLaN batched speed-up | " + " | ".join(
        f"{best['delan_serial', b] / best['delan_batched', b]:.1f}×" for b in batches) + " |")
    lines.append(f"| DeLaN {S} seeds batched, seed-samples/s | " + " | ".join(
        f"{rate('delan_batched', b, S):,.0f}" for b in batches) + " |")
    lines.append(f"| MLP {S} seeds one after another, s | " + " | ".join(
        f"{best['mlp_serial', b]:.2f}" for b in batches) + " |")
    lines.append(f"| MLP {S} seeds batched (seed-axis MLP), s | " + " | ".join(
        f"{best['mlp_batched', b]:.2f}" for b in batches) + " |")
    lines.append(f"| MLP batched speed-up | " + " | ".join(
        f"{best['mlp_serial', b] / best['mlp_batched', b]:.1f}×" for b in batches) + " |")
    lines += ["", "How to read it:", "",
              "- Aims (issue 6): DeLaN cost per sample at most 2× a plain MLP's; 10 seeds batched at least 4× "
              "faster than one after another.",
              "- Forward mode carries n = 2 Jacobian rows beside every value row through each layer, so a DeLaN "
              "step does about 3× the matmul and elementwise work of the MLP's; where the step is bound by that "
              "work (large batches) the ratio tends to 3×, where it is bound by per-op overhead (batch 32) it is lower.",
              "- Batching seeds removes per-op overhead (one op for S seeds); at batch 512 a single seed already "
              "amortises it, so the gain there is small.",
              "- For comparison (`../shared/notes/performance.md`, measured on other days, not in this run): the "
              "public DeLaN reference code ran 3.9× a plain MLP at batch 32 and 8× at batch 512; a forward-mode "
              "prototype 2.4× at batch 32."]
    text = "\n".join(lines) + "\n"
    print(text)
    return text


if __name__ == "__main__":
    out = main()
    if "--quick" not in sys.argv:
        path = Path(__file__).resolve().parent / "results" / "delan.md"
        path.write_text(out)
        print(f"wrote {path}")
