"""How much Dask's ``MALLOC_TRIM_THRESHOLD_=65536`` slows the studies' training, and why our
clusters start their workers without it (``studylib.parallel.glibc_trim_default``).

Dask's nanny sets that variable for every worker it starts (its configuration key
``distributed.nanny.pre-spawn-environ``), so that glibc returns freed memory to the system at once.
A training loop frees and reallocates its activations at every mini-batch, and then pays page faults
for them again. Each workload below runs in a fresh Python process, once with the variable set to
Dask's value and once without (glibc's default), the two taking turns for ``--repeats`` rounds.
The minimum time is kept, with the minor page faults of that run (``getrusage``). Torch runs on
one thread, as on our workers.

- ``delan``: one epoch of study 01's 10-seed DeLaN (8 × 32 tanh) on 20,000 samples, batch 512;
- ``lstm``: 200 updates of study 02's LSTM (1 layer of 100, 29 steps of 6 channels), batch 32;
- ``bigan``: one epoch of study 05's BiGAN at the paper's MICO IK size (3 × 256) on Da1's 8,000
  training samples, batch 128.

    .venv/bin/python benchmarks/bench_malloc_trim.py      # writes results/malloc_trim.md
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from provenance import commit_and_time  # noqa: E402
DASK_VALUE = "65536"

WORKLOAD = r'''
import json, resource, sys, time
import numpy as np, torch
torch.set_num_threads(1)
sys.path.insert(0, sys.argv[2])
which = sys.argv[1]
rng = np.random.default_rng(0)
if which == "delan":
    from studylib.learners.delan import DeLaNRegressor
    from studylib.trainer import TrainConfig
    X, y = rng.normal(size=(20000, 6)), rng.normal(size=(20000, 2))
    def run(epochs):
        DeLaNRegressor(n_dof=2, seeds=tuple(range(10)), config=TrainConfig(
            epochs=epochs, batch_size=512, lr=1e-3, patience=None, progress=False)).fit(X, y)
elif which == "bigan":
    from studylib.learners.gan import GANRegressor
    from studylib.trainer import TrainConfig
    X, Y = rng.normal(size=(8000, 3)), rng.normal(size=(8000, 3))
    Xv, Yv = rng.normal(size=(2000, 3)), rng.normal(size=(2000, 3))
    def run(epochs):
        GANRegressor("bigan", hidden_layers=3, hidden=256, activation="leaky_relu", negative_slope=0.1, sigma=0.2,
                     config=TrainConfig(epochs=epochs, batch_size=128, lr=1e-3, patience=None, seed=0,
                                        progress=False), seed=0).fit(X, Y, Xv, Yv)
else:
    from torch import nn
    lstm, head = nn.LSTM(6, 100, num_layers=1, batch_first=True), nn.Linear(100, 1)
    opt = torch.optim.Adam(list(lstm.parameters()) + list(head.parameters()))
    Xt, yt = torch.randn(32, 29, 6), torch.randn(32, 1)
    def run(epochs):  # an "epoch" here: 200 updates
        for _ in range(200 * epochs):
            opt.zero_grad()
            out, _ = lstm(Xt)
            ((head(out[:, -1]) - yt) ** 2).mean().backward()
            opt.step()
run(1)  # warm-up and set-up
f0, t0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, time.perf_counter()
run(1)
print(json.dumps({"s": time.perf_counter() - t0, "faults": resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0}))
'''


def measure(which: str, trim: str | None) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    env.update(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    if trim is not None:
        env["MALLOC_TRIM_THRESHOLD_"] = trim
    out = subprocess.run([sys.executable, "-c", WORKLOAD, which, str(ROOT)], env=env, capture_output=True,
                         text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "malloc_trim.md"))
    a = ap.parse_args()
    load0 = os.getloadavg()[0]
    best: dict = {}
    for which in ("delan", "lstm", "bigan"):
        for _ in range(a.repeats):
            for trim in (DASK_VALUE, None):  # taking turns
                r = measure(which, trim)
                if (which, trim) not in best or r["s"] < best[which, trim]["s"]:
                    best[which, trim] = r
        print(which, {str(k[1]): v for k, v in best.items() if k[0] == which}, flush=True)
    commit, when = commit_and_time()
    lines = ["# Dask's MALLOC_TRIM_THRESHOLD_ and the studies' training", "",
             f"`.venv/bin/python benchmarks/bench_malloc_trim.py --repeats {a.repeats}` on {when}, commit "
             f"`{commit}`; load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end (2 cores). "
             "Each workload is in its own process, on one thread, the minimum over the rounds (the script's docstring).", "",
             f"| workload | with MALLOC_TRIM_THRESHOLD_={DASK_VALUE} (s) | minor faults | glibc's default (s) | minor faults | slow-down |",
             "|---|---|---|---|---|---|"]
    for which, label in (("delan", "study 01: one epoch of a 10-seed DeLaN, 20,000 samples"),
                         ("lstm", "study 02: 200 LSTM updates, batch 32"),
                         ("bigan", "study 05: one BiGAN epoch, MICO IK at the paper's size")):
            d, g = best[which, DASK_VALUE], best[which, None]
            lines.append(f"| {label} | {d['s']:.2f} | {d['faults']:,} | {g['s']:.2f} | {g['faults']:,} | "
                         f"{d['s'] / g['s']:.1f}× |")
    Path(a.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
