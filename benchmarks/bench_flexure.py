"""Speed of the flexure manipulator's simulation loop (study 01) on this machine (not a test).

    .venv/bin/python benchmarks/bench_flexure.py [--seconds 10] [--repeats 3] [--out benchmarks/results/flexure.md]

Measures, at the plant's step (1e-4 s), steps per wall second of ``FlexurePlant.dataset`` (PD
tracking of a λ = 0.5 s, ±30 mm eq. 5 path, recording every step) for the full plant (all
unmodelled effects: the pivot shift moves the loop's closure point every step) and for the rigid
plant; beside them, PyBullet's own floor: ``stepSimulation`` alone on the closed mechanism, and
with the per-step state read and torque command. Best of ``--repeats`` (the machine is shared);
the load average is printed with the table. Aim (issue 6): >= 80k steps/s, >= 8x real time.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np


def _floor(plant, n: int) -> tuple[float, float]:
    """(bare step, step + state read + torque command) in steps/s on the closed mechanism."""
    with plant.session() as s:
        body, loop = plant.open(s, (0.01, 0.02))
        c = s.client
        step, states, cmd, mode = c.stepSimulation, c.getJointStates, c.setJointMotorControlArray, c.TORQUE_CONTROL
        t0 = time.perf_counter()
        for _ in range(n):
            step()
        bare = n / (time.perf_counter() - t0)
        t0 = time.perf_counter()
        for _ in range(n):
            states(body.id, [0, 1, 2, 3])
            cmd(body.id, [0, 1, 2, 3], mode, forces=(0.0, 0.0, 0.0, 0.0))
            step()
        io = n / (time.perf_counter() - t0)
    return bare, io


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None, help="also write the table (markdown) here")
    args = ap.parse_args()

    from studylib.plants.flexure import FlexureParams, FlexurePlant
    from studylib.trajectories import scale_to, smooth_random_nonperiodic

    full, rigid = FlexurePlant(), FlexurePlant(FlexureParams().rigid())
    dt = full.params.dt
    n = int(round(args.seconds / dt))
    t = np.arange(n) * dt
    xy = scale_to(smooth_random_nonperiodic(t, 0.5, length=args.seconds, n_channels=2, rng=0), 0.03)
    q_ref = full.reference(xy)
    rows = []
    for label, plant in (("dataset, full plant (pivot shift, cables, cogging)", full), ("dataset, rigid plant", rigid)):
        best = 0.0
        for _ in range(args.repeats):
            plant.dataset(q_ref, progress=False)
            best = max(best, plant.last_run["steps_per_s"])
        rows.append((label, best))
    bare = io = 0.0
    for _ in range(args.repeats):
        b, i = _floor(full, min(n, 50000))
        bare, io = max(bare, b), max(io, i)
    rows.append(("PyBullet floor: getJointStates + command + stepSimulation", io))
    rows.append(("PyBullet floor: stepSimulation alone (closed loop, 20 solver sweeps)", bare))
    load = os.getloadavg()
    lines = [f"Flexure manipulator (study 01), dt = {dt:g} s, {n} steps per run, best of {args.repeats}; "
             f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} on {os.cpu_count()} cores.", "",
             "| what | steps/s | real-time factor |", "|---|---|---|"]
    lines += [f"| {label} | {v:,.0f} | {v * dt:.1f} |" for label, v in rows]
    text = "\n".join(lines)
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        cmd = "    .venv/bin/python benchmarks/bench_flexure.py --seconds {:g} --repeats {} --out {}".format(
            args.seconds, args.repeats, args.out)
        note = ("Rows are measured one after another on a shared 2-core machine and the load changes "
                "between them: a floor row slower than a run row means the machine got busier. On a quiet "
                "machine every row is faster; the floors bound what any loop over this PyBullet body can do.")
        args.out.write_text(f"# Flexure plant simulation speed\n\nReproduce with\n\n{cmd}\n\n{text}\n\n{note}\n")


if __name__ == "__main__":
    main()
