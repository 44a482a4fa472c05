"""The trainer's two backends on the studies' MLP shapes: one epoch of minibatch Adam at batch 32,
``TrainConfig(backend="torch")`` against ``backend="numba"`` (:mod:`studylib.mlp_kernel`), through
:func:`studylib.trainer.train` itself (so both include its validation pass). Not a test; prints a
Markdown table. Run on a quiet machine, one BLAS and one torch thread:

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_mlp_kernel.py

Each row: the best of ``REPEATS`` one-epoch trainings of each backend from the same weights (the
numba backend's first call, which compiles, is left out), and the two epochs' validation losses,
which must agree to float rounding.
"""

import time

import numpy as np
import torch

from studylib.learners.mlp import build_mlp
from studylib.trainer import TrainConfig, set_seed, train

REPEATS = 3
SHAPES = [  # (what, inputs, hidden, outputs, training samples, activation)
    ("04: the wrist's MLP", 6, (64,), 3, 2800, "relu"),
    ("01: the residual FNN, chosen (2 x 8)", 6, (8, 8), 2, 140_000, "tanh"),
    ("01: the FNN size grid's largest (4 x 64)", 6, (64,) * 4, 2, 35_000, "tanh"),
    ("02: the fin's MLP (174-100x4-1)", 174, (100,) * 4, 1, 2460, "relu"),
    ("05: the baseline at 64 wide (ID, 5 layers)", 21, (64,) * 5, 7, 4800, "leaky_relu"),
    ("05: the baseline at the paper's 256 (ID, 5 layers)", 21, (256,) * 5, 7, 4800, "leaky_relu"),
]


def epoch(backend, n_in, hidden, n_out, X, y, act):
    set_seed(0)
    net = build_mlp(n_in, hidden, n_out, act, negative_slope=0.1)
    cfg = TrainConfig(epochs=1, batch_size=32, val_fraction=0.1, progress=False, backend=backend)
    t = time.perf_counter()
    h = train(net, X, y, cfg)
    return time.perf_counter() - t, h.val_loss[0]


def main():
    torch.set_num_threads(1)
    print("| network | samples | torch (s an epoch) | numba (s an epoch) | speed-up | val loss torch / numba |")
    print("|---|---|---|---|---|---|")
    for what, n_in, hidden, n_out, n, act in SHAPES:
        rng = np.random.default_rng(0)
        X = rng.standard_normal((n, n_in)).astype(np.float32)
        y = np.tanh(X[:, :n_out] + 0.1 * rng.standard_normal((n, n_out))).astype(np.float32)
        epoch("numba", n_in, hidden, n_out, X[:64], y[:64], act)  # compile
        t_t, v_t = min(epoch("torch", n_in, hidden, n_out, X, y, act) for _ in range(REPEATS))
        t_n, v_n = min(epoch("numba", n_in, hidden, n_out, X, y, act) for _ in range(REPEATS))
        print(f"| {what} | {n:,} | {t_t:.3f} | {t_n:.3f} | {t_t / t_n:.1f}x | {v_t:.6g} / {v_n:.6g} |")


if __name__ == "__main__":
    main()
