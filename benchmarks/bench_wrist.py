"""Speed of the haptic-wrist study's pieces on this machine (not a test; prints a table).

    .venv/bin/python benchmarks/bench_wrist.py [--targets 1000] [--epochs 20]

Measures: simulation steps per wall second of the wrist under position control, the MLP's
seconds per epoch (6 -> 64 -> 3, batch 32), and the LM-MLP and RBF fit times, on the same data.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from studylib.learners import LMMLPRegressor, MLPRegressor, RBFRegressor
from studylib.plants.wrist import WristPlant
from studylib.trainer import TrainConfig
from studylib.trajectories import gaussian_targets

RBF_CENTERS = 200  # k-means picks them among the samples: at least this many targets


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=1000, help=f"at least {RBF_CENTERS}, the RBF's centres")
    ap.add_argument("--epochs", type=int, default=20)
    args = ap.parse_args()
    if args.targets < RBF_CENTERS:
        ap.error(f"--targets must be at least {RBF_CENTERS} (one arrival sample a target; the RBF net "
                 f"picks its {RBF_CENTERS} centres among them), got {args.targets}")
    if args.epochs < 1:
        ap.error(f"--epochs must be at least 1, got {args.epochs}")
    torch.set_num_threads(1)

    plant = WristPlant()
    limits = np.asarray(plant.params.limits)
    targets = gaussian_targets(args.targets, -limits, limits, rng=np.random.default_rng(0))
    t0 = time.perf_counter()
    ds = plant.dataset(targets, progress=False)
    sim_s = time.perf_counter() - t0
    steps = ds.meta["n_steps"]
    rows = [("wrist simulation", f"{steps / sim_s:,.0f} steps/s", f"{sim_s:.2f} s for {args.targets} targets")]

    arrival = ds.select(ds.extras["phase"] == 0)
    X, y = arrival.features(("q", "qd")), arrival.tau
    t0 = time.perf_counter()
    MLPRegressor(hidden=(64,), config=TrainConfig(epochs=args.epochs, patience=None, progress=False)).fit(X, y)
    mlp_s = time.perf_counter() - t0
    rows.append(("MLP 6-64-3, batch 32", f"{mlp_s / args.epochs:.4f} s/epoch", f"{len(X)} samples"))
    for name, model in (("LM-MLP, 10 tanh", LMMLPRegressor(hidden=10, max_epochs=200)),
                        (f"RBF, {RBF_CENTERS} k-means centres", RBFRegressor(n_centers=RBF_CENTERS))):
        t0 = time.perf_counter()
        model.fit(X, y)
        rows.append((name, f"{time.perf_counter() - t0:.2f} s to fit", f"{len(X)} samples"))
    width = max(len(r[0]) for r in rows)
    for r in rows:
        print(f"{r[0]:<{width}}  {r[1]:>20}  {r[2]}")


if __name__ == "__main__":
    main()
