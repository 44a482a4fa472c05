"""Study 05's Table 3: the hyper-parameter search of section 3.4 (Hyperopt's TPE over Table 3's
choices, one search per task), each trial's cells trained and stored as sweep cells."""

from __future__ import annotations

import hyperopt
import numpy as np
from hyperopt import hp

from ...params import StudyParams
from ...seeds import child_stream
from .data import ROBOTS, TASKS
from .models import BASE, METHODS, net_config
from .sweep import run_sweep

TABLE3 = {"layers": (3, 4, 5, 6, 7, 8), "hidden": (128, 256, 512, 1024),
          "activation": ("relu", "sigmoid", "leaky_relu"), "negative_slope": (0.1, 0.3, 0.4, 0.5, 0.7, 0.9)}


def tune(P: StudyParams, data: dict, evals: int | None = None, space: dict | None = None, methods=None,
         jobs: int | None = None, scheduler: str | None = None) -> tuple[dict, dict]:
    """Hyperopt's TPE over Table 3's choices (``space``), one search per task, as section 3.4:
    "the cumulative performance of all proposed methods", the same choice for every method.

    A trial trains every method (``methods``, default all) on every robot of ``data`` at the
    largest data size and the middle σ of the grid, each training a sweep cell (run and stored by
    :func:`run_sweep`, so a rerun resumes); its loss is the sum of the validation RMSEs, each
    divided by the standard deviation of that robot's outputs (robots and units comparable).
    Returns ({task: arch}, {task: [(arch, loss), ...] in trial order}).
    """
    space = space or TABLE3
    evals = P.tune_evals if evals is None else int(evals)
    if evals < 1:
        raise ValueError(f"tune needs at least one evaluation, got {evals}")
    methods = tuple(METHODS) if methods is None else tuple(methods)
    size, sigma = max(P.sizes), sorted(P.sigmas)[(len(P.sigmas) - 1) // 2]
    best, trials_out = {}, {}
    for task in TASKS:
        robots = [r for r in ROBOTS if (r, task) in data]
        if not robots:
            continue
        scale = {r: float(np.std(data[(r, task)]["Y_pool"])) for r in robots}
        cells = [dict(robot=r, task=task, method=m, size=int(size), sigma=None if m == BASE else float(sigma))
                 for r in robots for m in methods]
        log = []

        def objective(arch, task=task, cells=cells, log=log, scale=scale):
            arch = {"layers": int(arch["layers"]), "hidden": int(arch["hidden"]),
                    "activation": str(arch["activation"]), "negative_slope": float(arch["negative_slope"])}
            net = net_config(P, {task: arch})
            res = run_sweep(cells, {k: v for k, v in data.items() if k[1] == task}, P, jobs=jobs,
                            scheduler=scheduler, net=net)
            loss = float(sum(r["val_rmse"] / scale[c["robot"]] for c, r in zip(cells, res)))
            log.append((arch, loss))
            return loss

        hs = {k: hp.choice(k, list(v)) for k, v in space.items()}
        trials = hyperopt.Trials()
        hyperopt.fmin(objective, hs, algo=hyperopt.tpe.suggest, max_evals=evals, trials=trials,
                      rstate=child_stream(P.seed, "tpe", task), show_progressbar=False)
        best[task] = min(log, key=lambda al: al[1])[0]
        trials_out[task] = log
    return best, trials_out
