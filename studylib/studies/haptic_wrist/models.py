"""Study 04's models (report §IV.B, Tables I, II and S1): the paper's MLP, the LM-trained MLP and
the RBF network (Table II's learners), each trained over the study's seeds and scored on the
paper's split, the feature-set runs of Tables I and S1, and a trained network as a feedforward
on raw inputs (for the closed loop)."""

from __future__ import annotations

import hashlib
import inspect
import json
from dataclasses import dataclass
from functools import partial

import numpy as np

from ... import metrics
from ...cache import Cache, array_digest, code_digest
from ...learners import LMMLPRegressor, MLPRegressor, RBFRegressor
from ...params import StudyParams
from ...results import budget_side
from ...plants import Dataset
from ...trainer import TrainConfig
from .data import CONTRAST, FEATURES, NAME, Split, split, zscore

# Table II's columns: our MLP, the fitnet stand-in, the RBF network (the paper's values: claims.PAPER_TABLE2)
LEARNERS = ("MLP (ours)", "LM-MLP (fitnet stand-in)", "RBF network")


def train_config(P: StudyParams, seed: int) -> TrainConfig:
    # the trainer's compiled epoch: the 6-64-3 MLP at batch 32 trains 9-13x faster (issue 15)
    return TrainConfig(epochs=P.epochs, batch_size=P.batch_size, lr=P.lr, patience=P.patience or None,
                       seed=seed, progress=P.progress, desc="MLP", backend="numba")


# The report's training (section IV.B): Adam, batch 32, at most 1000 epochs, the best-validation model
# kept (no early stopping is described); 4000 samples, split not given (ours is applied to both sides).
PAPER_EPOCHS = 1000
PAPER_BATCH = 32
PAPER_SAMPLES = 4000


def training_budget(P: StudyParams) -> list[dict]:
    """The budget table (:func:`studylib.results.budget_entry`'s keys) of the MLP's trainings: a cell
    here against the report's 1000 epochs. A cell with ``patience`` stops early, which the report's
    rule does not do, so its updates are a cap. The LM-trained MLP and the RBF network stand in for
    MATLAB fits whose settings the report does not give (MATLAB's defaults are used), so they have no
    paper side to compare."""
    n_train = int(round(P.n_targets * P.split[0]))
    paper_train = int(round(PAPER_SAMPLES * P.split[0]))
    rule = "early_stop" if P.patience else "epochs"
    here = lambda cells: budget_side(n_train, P.epochs, P.batch_size, cells, P.n_seeds, rule)
    paper = lambda cells: budget_side(paper_train, PAPER_EPOCHS, PAPER_BATCH, cells, 1)
    unknown = budget_side(None, None, None, None, None)
    rows = [
        ("MLP, Table I's three feature sets (§V)", paper(len(FEATURES)), here(len(FEATURES))),
        ("MLP during motion, the contrast (beyond the report)", unknown, here(1)),
        ("MLP at each effort-noise level (beyond the report)", unknown, here(len(P.noise_effort_std))),
        ("LM-trained MLP, fitnet stand-in (Table II; settings not given)", unknown,
         budget_side(n_train, P.lm_max_epochs, n_train, 1, P.n_seeds, "early_stop")),
    ]
    return [{"experiment": name, "paper": p, "profile": q} for name, p, q in rows]


def seeds_of(P: StudyParams) -> list[int]:
    """The seeds of every learner: seed, seed + 1, ..., seed + n_seeds - 1."""
    return [P.seed + k for k in range(P.n_seeds)]


def errors(y, yhat) -> dict:
    return {"rmse": metrics.rmse(y, yhat), "nrmse": metrics.nrmse(y, yhat),
            "rmse_joint": metrics.rmse(y, yhat, axis=0).tolist()}


def _evaluate(model, X, y, s: Split) -> dict:
    return {"train": errors(y[s.train], model.predict(X[s.train])),
            "test": errors(y[s.test], model.predict(X[s.test]))}


def fit_mlp(X, y, s: Split, P: StudyParams, seed: int) -> tuple[MLPRegressor, dict]:
    """The paper's network (hidden ReLU layer, linear output, MSE, Adam, best-validation weights)."""
    model = MLPRegressor(hidden=(P.hidden,), activation="relu", scale_X=False,
                         config=train_config(P, seed), seed=seed)
    model.fit(X[s.train], y[s.train], X[s.val], y[s.val])
    return model, _evaluate(model, X, y, s)


def fit_mlp_seeds(X, y, s: Split, P: StudyParams, seeds) -> list[tuple[MLPRegressor, dict]]:
    """``fit_mlp`` for each of ``seeds``, the seeds trained together in one seed-batched network:
    each seed is initialised, shuffled, early-stopped and restored as its own one-seed fit would
    be (equal to it to float rounding), for little more than the cost of one."""
    model = MLPRegressor(hidden=(P.hidden,), activation="relu", scale_X=False,
                         config=train_config(P, seeds[0]), seeds=list(seeds))
    model.fit(X[s.train], y[s.train], X[s.val], y[s.val])
    return [(m, _evaluate(m, X, y, s)) for m in (model.for_seed(k) for k in seeds)]


def fit_lm_mlp(X, y, s: Split, P: StudyParams, seed: int):
    model = LMMLPRegressor(hidden=P.lm_hidden, max_epochs=P.lm_max_epochs, seed=seed)
    model.fit(X[s.train], y[s.train], X[s.val], y[s.val])
    return model, _evaluate(model, X, y, s)


def fit_rbf(X, y, s: Split, P: StudyParams, seed: int):
    model = RBFRegressor(n_centers=min(P.rbf_centers, len(s.train)), centers="kmeans",
                         scale_X=False, seed=seed)
    model.fit(X[s.train], y[s.train])
    return model, _evaluate(model, X, y, s)


def each_seed(fit):
    """A one-seed ``fit(X, y, s, P, seed)`` as a many-seed one (``fit_mlp_seeds``'s signature)."""
    def fit_seeds(X, y, s, P, seeds):
        return [fit(X, y, s, P, seed) for seed in seeds]
    fit_seeds.__name__ = f"{fit.__name__}_seeds"
    return fit_seeds


# Table II's learners as many-seed fits, in LEARNERS' order
FITS = dict(zip(LEARNERS, (fit_mlp_seeds, each_seed(fit_lm_mlp), each_seed(fit_rbf))))


# -- every fit of the study through the shared cached map: stored as each finishes ---------------
FIT_CODE = ("studylib.learners.mlp", "studylib.learners.lm_mlp", "studylib.learners.rbf", "studylib.trainer",
            "studylib.metrics")
TRAINING_FIELDS = ("epochs", "batch_size", "lr", "patience", "hidden", "lm_hidden", "lm_max_epochs", "rbf_centers")


@dataclass(frozen=True)
class FitJob:
    """One learner over seeds on one data set (X, y) and split: what ``FITS[learner]`` is given."""

    learner: str
    X: np.ndarray
    y: np.ndarray
    s: Split
    seeds: tuple


def fit_code_digest() -> str:
    """SHA-256 of what a fit runs: the three learners, the trainer and the metrics (with what they
    import) and the source of the functions here that build and score a fit."""
    h = hashlib.sha256(code_digest(FIT_CODE).encode())
    for fn in FIT_FUNCTIONS:
        h.update(inspect.getsource(fn).encode())
    return h.hexdigest()


def _run_fit(job: FitJob, P: StudyParams) -> list:
    return FITS[job.learner](job.X, job.y, job.s, P.replace(progress=False), list(job.seeds))


FIT_FUNCTIONS = (train_config, errors, _evaluate, fit_mlp, fit_mlp_seeds, fit_lm_mlp, fit_rbf, each_seed, _run_fit)


def _fits_to_arrays(fits: list) -> dict:
    arrays = {"errors": np.frombuffer(json.dumps([res for _, res in fits]).encode(), dtype=np.uint8)}
    for k, (model, _) in enumerate(fits):
        arrays |= {f"m{k}/{name}": a for name, a in model.to_arrays().items()}
    return arrays


def _unfitted(learner: str, P: StudyParams, seed: int, seeds, n_train: int):
    """The learner ``FITS[learner]`` gives for ``seed`` of ``seeds``, unfitted (what its stored
    arrays load into; the MLP's seeds trained together share the first seed's configuration)."""
    if learner == LEARNERS[0]:
        return MLPRegressor(hidden=(P.hidden,), activation="relu", scale_X=False,
                            config=train_config(P.replace(progress=False), seeds[0]), seed=seed)
    if learner == LEARNERS[1]:
        return LMMLPRegressor(hidden=P.lm_hidden, max_epochs=P.lm_max_epochs, seed=seed)
    return RBFRegressor(n_centers=min(P.rbf_centers, n_train), centers="kmeans", scale_X=False, seed=seed)


def fit_all(jobs: list[FitJob], P: StudyParams, desc: str = "fits") -> list[list]:
    """``[FITS[job.learner](X, y, s, P, seeds) for job in jobs]`` through the shared cached map: the
    stored fits are loaded (their models from plain arrays), the others run on the executor and
    each is stored as it finishes. A fit's key: its learner, the content of X, y and the split,
    its seeds, the fields of P it reads and :func:`fit_code_digest`."""
    training, code = {f: getattr(P, f) for f in TRAINING_FIELDS}, fit_code_digest()
    keys = [{"learner": j.learner, "data": array_digest({"X": j.X, "y": j.y, "train": j.s.train, "val": j.s.val,
                                                          "test": j.s.test}),
             "seeds": list(j.seeds), "training": training, "code": code} for j in jobs]
    stored = Cache(P.data_dir or None).map(f"{NAME}/fits", keys, partial(_run_fit, P=P), jobs,
                                           encode=_fits_to_arrays, desc=desc if P.progress else None)
    out = []
    for job, arrays in zip(jobs, stored):
        res = json.loads(np.asarray(arrays["errors"], dtype=np.uint8).tobytes().decode())
        models = [_unfitted(job.learner, P, seed, job.seeds, len(job.s.train)).load_arrays(
            {name.split("/", 1)[1]: a for name, a in arrays.items() if name.startswith(f"m{k}/")})
            for k, seed in enumerate(job.seeds)]
        out.append(list(zip(models, res)))
    return out


def mean_over_seeds(runs: list[dict]) -> dict:
    """{train,test}×{rmse,nrmse} averaged over seeds, with the std as ``*_std`` and the values of
    the seeds, in order, as ``*_seeds`` (the claims' intervals are computed from those)."""
    out = {}
    for part in ("train", "test"):
        for m in ("rmse", "nrmse"):
            vals = np.array([r[part][m] for r in runs])
            out[f"{part}_{m}"] = float(vals.mean())
            out[f"{part}_{m}_std"] = float(vals.std())
            out[f"{part}_{m}_seeds"] = vals.tolist()
    out["test_rmse_joint"] = np.mean([r["test"]["rmse_joint"] for r in runs], axis=0).tolist()
    return out


def run_features(ds: Dataset, P: StudyParams, learner: str = LEARNERS[0], features=FEATURES,
                 models: dict | None = None) -> dict:
    """Train ``learner`` (one of :data:`LEARNERS`) on each feature set over the ``n_seeds`` seeds,
    every feature set's fit in one :func:`fit_all` call: {feature: mean errors}.

    models: if a dict is given, the models of the seeds (a list, in seed order) of each feature set
    are stored in it under the feature set's name (reused as feedforwards in section 7).
    """
    y = ds.tau
    s = split(len(ds), P)
    names = list(features)
    jobs = [FitJob(learner, zscore(ds.features(features[name])), y, s, tuple(seeds_of(P))) for name in names]
    table = {}
    for name, fits in zip(names, fit_all(jobs, P, desc="feature sets")):
        if models is not None:
            models[name] = [model for model, _ in fits]
        table[name] = mean_over_seeds([res for _, res in fits])
    return table


def run_baselines(ds: Dataset, P: StudyParams, mlp_row: dict) -> dict:
    """Table II: our MLP (from Table I) against the LM-trained MLP and the RBF net, on q and q̇,
    with the same seeds."""
    X = zscore(ds.features(FEATURES["q,dq"]))
    s = split(len(ds), P)
    fits = fit_all([FitJob(label, X, ds.tau, s, tuple(seeds_of(P))) for label in LEARNERS[1:]], P,
                   desc="baselines")
    rows = {LEARNERS[0]: mlp_row}
    for label, f in zip(LEARNERS[1:], fits):
        rows[label] = mean_over_seeds([res for _, res in f])
    return rows


def contrast(ds_arrival: Dataset, ds_motion: Dataset, P: StudyParams, t1: dict,
             models: dict | None = None) -> dict:
    """Table S1's numbers: each CONTRAST feature set at arrival (reusing Table I) and in motion.

    models: if a dict is given, the first seed's model of each motion feature set goes into it
    (see ``run_features``).
    """
    at_arrival = {k: t1[k] for k in CONTRAST if k in t1}
    at_arrival.update(run_features(ds_arrival, P, features={k: v for k, v in CONTRAST.items() if k not in t1}))
    return {"arrival": at_arrival, "motion": run_features(ds_motion, P, features=CONTRAST, models=models)}


@dataclass
class Feedforward:
    """A learned inverse model on raw inputs (z-scored with its training set's mean and std)."""

    model: object
    cols: tuple
    mean: np.ndarray
    sd: np.ndarray

    def torque(self, traj) -> np.ndarray:
        """Torques (N, 3) N·m for the arrays ``cols`` of ``traj`` (a Trajectory or a Dataset), batched."""
        X = np.hstack([np.asarray(getattr(traj, c), dtype=float) for c in self.cols])
        return self.model.predict((X - self.mean) / self.sd)


def feedforward(model, ds: Dataset, cols) -> Feedforward:
    """A model trained on ``zscore(ds.features(cols))`` (as Tables I and S1 are) as a Feedforward."""
    X = ds.features(tuple(cols))
    mean, sd = X.mean(axis=0), X.std(axis=0)
    return Feedforward(model, tuple(cols), mean, np.where(sd > 0, sd, 1.0))


def fit_feedforward(ds: Dataset, cols, P: StudyParams, seed: int | None = None) -> tuple[Feedforward, dict]:
    """Train the paper's MLP on ``cols`` of ``ds`` exactly as Table I does (same z-score, split
    and seed), keeping the z-score so the model can be fed a reference trajectory."""
    X = zscore(ds.features(tuple(cols)))
    model, res = fit_mlp(X, ds.tau, split(len(ds), P), P, P.seed if seed is None else seed)
    return feedforward(model, ds, cols), res

