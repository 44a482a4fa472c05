"""Study 04's models (report §IV.B, Tables I, II and S1): the paper's MLP, the LM-trained MLP and
the RBF network (Table II's learners), each trained over the study's seeds and scored on the
paper's split, the feature-set runs of Tables I and S1, and a trained network as a feedforward
on raw inputs (for the closed loop)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import metrics
from ...learners import LMMLPRegressor, MLPRegressor, RBFRegressor
from ...params import StudyParams
from ...plants import Dataset
from ...trainer import TrainConfig
from .data import CONTRAST, FEATURES, Split, split, zscore

# Table II's columns: our MLP, the fitnet stand-in, the RBF network (the paper's values: claims.PAPER_TABLE2)
LEARNERS = ("MLP (ours)", "LM-MLP (fitnet stand-in)", "RBF network")


def train_config(P: StudyParams, seed: int) -> TrainConfig:
    return TrainConfig(epochs=P.epochs, batch_size=P.batch_size, lr=P.lr,
                       patience=P.patience or None, seed=seed, progress=P.progress, desc="MLP")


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


def run_features(ds: Dataset, P: StudyParams, fit=fit_mlp_seeds, features=FEATURES, models: dict | None = None) -> dict:
    """Train ``fit`` on each feature set over the ``n_seeds`` seeds: {feature: mean errors}.

    fit: ``fit(X, y, split, P, seeds) -> [(model, errors) per seed]``.
    models: if a dict is given, the models of the seeds (a list, in seed order) of each feature set
    are stored in it under the feature set's name (reused as feedforwards in section 7).
    """
    y = ds.tau
    s = split(len(ds), P)
    table = {}
    for name, cols in features.items():
        X = zscore(ds.features(cols))
        fits = fit(X, y, s, P, seeds_of(P))
        if models is not None:
            models[name] = [model for model, _ in fits]
        table[name] = mean_over_seeds([res for _, res in fits])
    return table


def run_baselines(ds: Dataset, P: StudyParams, mlp_row: dict) -> dict:
    """Table II: our MLP (from Table I) against the LM-trained MLP and the RBF net, on q and q̇,
    with the same seeds."""
    X = zscore(ds.features(FEATURES["q,dq"]))
    y = ds.tau
    s = split(len(ds), P)
    rows = {LEARNERS[0]: mlp_row}
    for label in LEARNERS[1:]:
        rows[label] = mean_over_seeds([res for _, res in FITS[label](X, y, s, P, seeds_of(P))])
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

