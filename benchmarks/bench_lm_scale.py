"""What one Levenberg-Marquardt step of the LM-MLP costs as the training set grows, on one core.

    OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_lm_scale.py [--sizes 1000 4000 16000] [--repeats 3]

Study 06's paper profile trains the LM-MLP (:mod:`studylib.learners.lm_mlp`) on up to 16,000
samples of the Fetch arm: 24 inputs, 20 tanh units, 8 outputs, so 668 weights and a Jacobian of
8·N rows. Each worker of the executor is single-threaded, so this benchmark is run with one BLAS
thread too. The learner used MINPACK's ``lmder`` (``scipy.optimize.least_squares(method="lm")``)
until this benchmark's result (79e9443) showed it 14-22x slower than the normal equations; it now
takes ``trainlm``'s step (:func:`studylib.learners.lm_mlp.lm_step`). Both are timed here.

For each shape (the wrist, the MICO and the Fetch of the matrix) and size it times, on random
standardised data at a Nguyen-Widrow start:

- ``jacobian``: one call of the learner's analytic Jacobian (N·k, P);
- ``minpack step``: one ``least_squares(method="lm")`` run capped at a few function evaluations,
  divided by the Jacobian evaluations it made (MINPACK factors the whole Jacobian by QR at each);
- ``normal equations``: the learner's ``lm_step``, JᵀJ (BLAS) and a Cholesky solve of
  (JᵀJ + μI) δ = -Jᵀr, the form of MATLAB's ``trainlm``, which the learner stands in for.

Timing only; the minimum over ``--repeats``. Writes ``benchmarks/results/lm_scale.md``. Run it on a
quiet core, or say what else ran with ``--note``.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

import numpy as np
import scipy
from scipy.optimize import least_squares

from studylib.learners.lm_mlp import jacobian, lm_step, n_weights, nguyen_widrow_init, residuals

sys.path.insert(0, str(Path(__file__).resolve().parent))
from provenance import best_of, commit_and_time  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
# (name, inputs d = 3 joints x (q, qd, qdd), outputs k): the matrix's torque-controlled arms
SHAPES = (("wrist", 9, 3), ("mico", 12, 4), ("fetch", 24, 8))
HIDDEN = 20  # study 06's lm_hidden


def measure(d: int, k: int, n: int, repeats: int, rng) -> dict:
    X = rng.standard_normal((n, d))
    Y = rng.standard_normal((n, k))
    theta = nguyen_widrow_init(d, HIDDEN, k, rng)
    P = n_weights(d, HIDDEN, k)
    t_jac = best_of(repeats, lambda: jacobian(theta, X, Y, HIDDEN))

    counts = {}

    def minpack():
        res = least_squares(residuals, theta, jac=jacobian, method="lm", args=(X, Y, HIDDEN),
                            max_nfev=4)
        counts["njev"] = max(int(res.njev or 1), 1)

    t_mp = best_of(repeats, minpack) / counts["njev"]

    J = jacobian(theta, X, Y, HIDDEN)
    r = residuals(theta, X, Y, HIDDEN)

    def normal():
        lm_step(J.T @ J, J.T @ r, 1e-3)

    t_ne = best_of(repeats, normal)
    return {"rows": n * k, "weights": P, "jacobian_s": t_jac, "minpack_step_s": t_mp, "njev": counts["njev"],
            "normal_eq_s": t_ne}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 4000, 16000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--note", default="")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    rows = []
    for name, d, k in SHAPES:
        for n in args.sizes:
            m = measure(d, k, n, args.repeats, rng)
            rows.append((name, n, m))
            print(f"{name:6} N={n:6}: J {m['rows']}x{m['weights']}: jacobian {m['jacobian_s']:.3f} s, "
                  f"minpack step {m['minpack_step_s']:.3f} s ({m['njev']} Jacobians), "
                  f"normal equations {m['normal_eq_s']:.3f} s", flush=True)
    commit, when = commit_and_time()
    lines = [
        "# One Levenberg-Marquardt step of the LM-MLP against the training size",
        "",
        f"Commit {commit}, {when}.",
        "",
        f"`OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')} .venv/bin/python benchmarks/bench_lm_scale.py "
        f"--sizes {' '.join(map(str, args.sizes))} --repeats {args.repeats}`; {platform.processor() or platform.machine()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}. Minimum over {args.repeats} repeats, seconds."
        + (f" {args.note}" if args.note else ""),
        "",
        "| plant shape | samples | Jacobian (rows × weights) | jacobian() s | MINPACK step s | normal equations s | MINPACK / normal |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, n, m in rows:
        lines.append(f"| {name} | {n:,} | {m['rows']:,} × {m['weights']} | {m['jacobian_s']:.3f} | "
                     f"{m['minpack_step_s']:.3f} | {m['normal_eq_s']:.3f} | {m['minpack_step_s'] / m['normal_eq_s']:.0f}× |")
    out = ROOT / "benchmarks" / "results" / "lm_scale.md"
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
