"""Speed of study 03's delta rule: the numpy reference (one iteration a call, vectorised across
seeds) against the compiled rule that ``train`` uses (numba, many iterations a call), in
iterations and presentations (one pattern to one network) per second, by seeds trained side by
side; and the arm's simulation loop.

    .venv/bin/python benchmarks/bench_delta_rule.py [--markdown benchmarks/results/delta_rule.md]

Each figure is the best of 3 repeats. Say what else ran on the machine when you quote one.
"""

import argparse
import time

import numpy as np

from studylib import studies
from studylib.plants.arm2r import Arm2RPlant, square_command
from studylib.studies import underactuated_2r as u2


def _setup(n_seeds: int, iterations: int):
    rng = np.random.default_rng(0)
    X, d = rng.uniform(0.1, 0.9, (75, 3)), rng.uniform(0.1, 0.9, 75)
    order = np.concatenate([rng.permuted(np.tile(np.arange(75), (n_seeds, 1)), axis=1)
                            for _ in range(iterations // 75 + 1)], axis=1)
    return X, d, order, u2.Net.init(3, 25, n_seeds, 0.5, 0)


def bench_numpy(n_seeds: int, iterations: int = 5000) -> float:
    X, d, order, net = _setup(n_seeds, iterations)
    rows = np.arange(n_seeds)
    t0 = time.perf_counter()
    for t in range(iterations):
        idx = order[rows, t]
        u2.delta_rule_step(net, X[idx], d[idx], 0.9)
    return iterations / (time.perf_counter() - t0)


def bench_compiled(n_seeds: int, iterations: int = 200_000) -> float:
    X, d, order, net = _setup(n_seeds, iterations)
    u2.delta_rule_steps(net, X, d, order, 0, 10, 0.9)  # compile outside the clock
    t0 = time.perf_counter()
    u2.delta_rule_steps(net, X, d, order, 0, iterations, 0.9)
    return iterations / (time.perf_counter() - t0)


def bench_train(n_seeds: int, iterations: int = 200_000) -> float:
    """``train`` end to end (75-iteration calls, the learning curve every 5,000 iterations)."""
    P = studies.resolve(u2.STUDY, "ci").replace(iterations=iterations, long_iterations=iterations,
                                                record_every=5000, n_seeds=n_seeds, progress=False)
    X, d, _, _ = _setup(1, 1)
    return iterations / u2.train(X, d, P).wall_s


def bench_plant(seconds: float = 20.0) -> float:
    plant = Arm2RPlant()
    t = np.arange(int(seconds / plant.params.dt)) * plant.params.dt
    plant.dataset(square_command(t, 0.15, 4.0), progress=False)
    return plant.last_run["steps_per_s"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", help="also write the table to this file")
    args = ap.parse_args()
    rows = ["| seeds | numpy reference (it/s) | compiled (it/s) | train() (it/s) | compiled (presentations/s) | speed-up |",
            "|---|---|---|---|---|---|"]
    for S in (1, 5, 20):
        ref = max(bench_numpy(S) for _ in range(3))
        fast = max(bench_compiled(S) for _ in range(3))
        whole = max(bench_train(S) for _ in range(3))
        rows.append(f"| {S} | {ref:,.0f} | {fast:,.0f} | {whole:,.0f} | {S * fast:,.0f} | {fast / ref:.1f}x |")
    text = "\n".join(rows) + f"\n\n2R arm with Coulomb friction, 1 ms steps: {bench_plant():,.0f} steps/s\n"
    print(text)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write("# Study 03's delta rule, numpy against compiled\n\n"
                    "`.venv/bin/python benchmarks/bench_delta_rule.py --markdown benchmarks/results/delta_rule.md`"
                    " (best of 3 repeats each)\n\n" + text)


if __name__ == "__main__":
    main()
