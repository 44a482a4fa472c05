"""Cost of study 05's sweep cells: one training per method at a chosen robot, task and size.

    .venv/bin/python benchmarks/bench_sweep.py                      # default profile, Fetch ID, Da6
    .venv/bin/python benchmarks/bench_sweep.py --profile paper --robot mico --task ik --size 1

Runs each method's cell in-process, one after another, on one thread (as a sweep worker does),
and prints seconds per training, the test RMSE and the time of one prediction, with the
profile's network size and epochs. Multiply by the grid (``gan_ik_id.grid``) for a sweep's
core-seconds. Timings drift with other load on the machine: compare methods within one run.
"""

from __future__ import annotations

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="default", choices=("ci", "default", "paper"))
    ap.add_argument("--robot", default="fetch", choices=("mico", "fetch"))
    ap.add_argument("--task", default="id", choices=("ik", "id"))
    ap.add_argument("--size", type=int, default=None, help="data size in units (default: the profile's largest)")
    ap.add_argument("--sigma", type=float, default=0.2)
    ap.add_argument("--methods", nargs="*", default=None)
    args = ap.parse_args()

    from studylib import studies
    from studylib.cache import Cache
    from studylib.studies import gan_ik_id as gi
    from studylib.trainer import reproducible

    reproducible(0)
    P = studies.resolve(gi.STUDY, args.profile)
    size = args.size or max(P.sizes)
    trajs = gi.make_trajectories(P, robots=(args.robot,), jobs=1)
    pool = gi.pools(trajs[args.robot], args.task)
    files, _ = gi.store_pools({"pool": pool}, Cache(P.data_dir or None))
    path = files["pool"]
    split = {"data_unit": P.data_unit, "val_fraction": P.val_fraction, "seed": P.seed}
    print(f"profile {P.profile}: {args.robot} {args.task} Da{size} ({size * P.data_unit} samples), "
          f"{P.hidden} units, {P.epochs} epochs, batch {P.batch_size}, DualGAN critic steps {P.critic_steps}")
    print("| method | train s | test RMSE | one prediction ms |\n|---|---|---|---|")
    for m in args.methods or list(gi.METHODS):
        cell = dict(robot=args.robot, task=args.task, method=m, size=size,
                    sigma=None if m == gi.BASE else args.sigma)
        t0 = time.perf_counter()
        r = gi.run_cell({"cell": cell, "net": gi.net_config(P), "seed": P.seed, "split": split, "pool": path})
        print(f"| {m} | {time.perf_counter() - t0:.1f} | {r['test_rmse']:.4g} | {r['infer_ms']:.3f} |", flush=True)


if __name__ == "__main__":
    main()
