"""Study 04: inverse dynamics of a 3-DOF haptic wrist learned by a one-hidden-layer MLP.

Paper: "Dynamic System Identification of a Haptic Wrist using ANN" (course project, University
of Alberta; ``shared/seeds/04_haptic_wrist_inverse_dynamics_ann.txt``). The robot is sent by its
own position controller to 4000 Gaussian-drawn joint targets; at each target the joint state
(q, q̇) and the effort τ are logged; an MLP 6 → 64 ReLU → 3 learns τ̂ = H(q, q̇) (eq. 2), and
the same with q or q̇ alone. Baselines: MATLAB's fitnet (LM-trained tanh MLP) and an RBF network.

Everything the notebook computes lives here, so it is tested: the data set, the paper's
normalisation and split, the training of each model, Tables I/II and the scorecard's claims.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from .. import claims as engine
from .. import control, metrics
from ..cache import Cache
from ..learners import LMMLPRegressor, MLPRegressor, RBFRegressor
from ..learners.lm_mlp import n_weights
from ..params import ParameterError, StudyParams, bounded
from ..plants import Dataset
from ..plants.wrist import WristParams, WristPlant
from ..trainer import TrainConfig, split_indices
from ..trajectories import Trajectory, gaussian_targets, scale_to, smooth_random
from . import Study

NAME = "04_haptic_wrist"

# Feature sets of Table I: the paper's column names and the Dataset arrays they stack.
FEATURES = {"q,dq": ("q", "qd"), "q": ("q",), "dq": ("qd",)}
# Our contrast (Table S1): the same network with the acceleration added, as eq. 1 needs in motion.
CONTRAST = {"q": ("q",), "q,dq": ("q", "qd"), "q,dq,ddq": ("q", "qd", "qdd")}


@dataclass(frozen=True)
class Params(StudyParams):
    # Each field's accepted range is declared with it (params.bounded); check() adds the
    # rules that join several fields.
    n_targets: int = bounded(50, 1_000_000)          # Gaussian joint targets (paper: 4000), one sample each
    sigma_fraction: float = bounded(0, 1, lo_open=True)  # target std per joint / half the joint range
    split: tuple[float, ...] = bounded(0, 1, lo_open=True, hi_open=True, length=3)  # train/val/test
    hidden: int = bounded(1, 100_000)                # hidden ReLU units (paper: 64)
    epochs: int = bounded(1, 100_000)                # maximum epochs (paper: 1000)
    patience: int = bounded(0, 100_000)              # early-stopping patience; 0 = all epochs, keep the best
    batch_size: int = bounded(1, 1_000_000)          # paper: 32
    lr: float = bounded(0, 10, lo_open=True)         # Adam learning rate (paper: not stated; PyTorch's 1e-3)
    n_seeds: int = bounded(1, 1_000)                 # independent trainings per model (mean ± std reported)
    lm_hidden: int = bounded(1, 10_000)              # fitnet hidden units (MATLAB default: 10)
    lm_max_epochs: int = bounded(1, 100_000)         # trainlm epochs (MATLAB default: 1000)
    rbf_centers: int = bounded(1, 100_000)           # RBF network centres
    # Beyond the report (section 7: closed loop; section 8: sensor noise). Chosen before any run.
    track_duration: float = bounded(0, 600, lo_open=True)    # s, length (= period) of the reference
    track_wavelength: float = bounded(0, 600, lo_open=True)  # s, its shortest wavelength (smoothness)
    track_amplitude: float = bounded(0, 1, lo_open=True)     # peak |q_ref| per joint / that joint's limit
    track_bandwidth: float = bounded(0, 10_000, lo_open=True)  # rad/s, PD ω: kp = M_jj(0)·ω², kd = 2·M_jj(0)·ω
    noise_counts_per_rev: int = bounded(0, 2**31 - 1)        # encoder counts per revolution (0 = ideal)
    noise_effort_std: tuple[float, ...] = bounded(0, 100)    # N·m, effort-noise levels of the sweep

    def check(self):
        if abs(sum(self.split) - 1) > 1e-9:
            raise ParameterError(f"parameter 'split' must sum to 1, got {self.split} (sum {sum(self.split):g})")
        sizes = [len(part) for part in split_indices(self.n_targets, self.split, seed=0)]
        for part, size in zip(("training", "validation", "test"), sizes):
            if size == 0:
                raise ParameterError(f"parameter 'split' {self.split} leaves the {part} set empty on "
                                     f"n_targets = {self.n_targets} samples (sizes {sizes})")
        weights = n_weights(6, self.lm_hidden, 3)  # the LM fit of q, q̇ → τ needs residuals ≥ weights
        if 3 * sizes[0] < weights:
            raise ParameterError(f"parameter 'lm_hidden' = {self.lm_hidden} gives the LM-trained MLP {weights} "
                                 f"weights, more than the {3 * sizes[0]} residuals of {sizes[0]} training "
                                 f"samples (n_targets = {self.n_targets}, split {self.split})")


PROFILES = {
    "ci": dict(n_targets=240, epochs=15, patience=0, n_seeds=1, lm_max_epochs=30, rbf_centers=30,
               progress=False, track_duration=2.0, noise_effort_std=(0.1, 1.0)),
    # The report's sizes. It trained each model once; one training gives no seed interval, so
    # every claim about a learner would be untestable: the paper profile keeps default's seeds.
    "paper": dict(n_targets=4000, epochs=1000, patience=0, n_seeds=5, lm_max_epochs=1000,
                  rbf_centers=200),
}


# -- the claims, declared before any run (verdicts: studylib.claims) -----------------------------
PAPER_TABLE1 = {  # Table I of the paper
    "q,dq": {"train_rmse": 0.1266, "train_nrmse": 0.1492, "test_rmse": 0.1292, "test_nrmse": 0.1466},
    "q": {"train_rmse": 0.1276, "train_nrmse": 0.1504, "test_rmse": 0.1293, "test_nrmse": 0.1469},
    "dq": {"train_rmse": 0.1641, "train_nrmse": 0.1934, "test_rmse": 0.1669, "test_nrmse": 0.1895},
}
PAPER_TABLE2 = {  # Table II of the paper
    "MLP (ours)": {"train_rmse": 0.1266, "test_rmse": 0.1292},
    "LM-MLP (fitnet stand-in)": {"train_rmse": 0.1670, "test_rmse": 0.1675},
    "RBF network": {"train_rmse": 0.1210, "test_rmse": 0.1505},
}
LEARNERS = tuple(PAPER_TABLE2)  # Table II's columns: our MLP, the fitnet stand-in, the RBF network

# Thresholds, read from the report's words (§V) and fixed before any of our numbers were seen (their
# sizes date from the study's first version; the audit of issue 14 changed only their form):
SAME_WITHIN = 0.05    # q vs q, q̇: "they are almost the same" (Table I: 0.1 % apart on test). Two-sided:
                      # q alone far *better* would not be "the same" either
CLEARLY_WORSE = 0.15  # q̇ alone: "only choosing dq is not performing good" (Table I: 29 % above q, q̇)
CLOSE_GAP = 0.15      # "testing errors are higher ... but the difference is acceptable, and so there is
                      # no concern over overfitting" (Table I: test ≤ 2 % above train, every column)
ERROR_FACTOR = 2.0    # "the error ranges are acceptable but they are not great": about the report's
                      # test NRMSE 0.1466 (Table I, q, dq), within this factor
# Beyond the report (§7 of the notebook), fixed before the closed loop first ran:
GRAVITY_LIKE = 0.25   # "acts as gravity compensation": tracking RMSE within 25 % of PD + G(q_ref)
MOTION_GAIN = 2.0     # the motion-trained model tracks at least 2× better than the arrival model
FF_GAIN = 10.0        # at this PD bandwidth feedforward matters: exact model ≥ 10× better than PD alone


def _paper_ratio(a: str, b: str, part: str = "test") -> float:
    return round(PAPER_TABLE1[a][f"{part}_rmse"] / PAPER_TABLE1[b][f"{part}_rmse"], 4)


CLAIMS = (
    engine.Band(
        "q_alone_suffices",
        f"Adding the velocities to the positions changes little: the test RMSE with q alone is within "
        f"±{SAME_WITHIN:.0%} of that with q and q̇ (§V: 'almost the same'; per-seed ratio q / q+q̇)",
        paper_value=_paper_ratio("q", "q,dq"), lo=round(1 / (1 + SAME_WITHIN), 4), hi=1 + SAME_WITHIN),
    engine.Every(
        "dq_alone_worse",
        f"Velocities alone are clearly worse: the test RMSE with q̇ alone is at least {1 + CLEARLY_WORSE:.2f}× "
        "that with q and q̇ and that with q alone (§V; per-seed ratios)",
        paper_value={"dq / q,dq": _paper_ratio("dq", "q,dq"), "dq / q": _paper_ratio("dq", "q")},
        op=">=", threshold=1 + CLEARLY_WORSE, direction=1.0),
    engine.Every(
        "no_overfitting",
        f"No sign of over-fitting: for every feature set the test RMSE is at most {CLOSE_GAP:.0%} above "
        "the training RMSE (§V, Table I; per-seed ratio test / train)",
        paper_value={f: round(row["test_rmse"] / row["train_rmse"], 4) for f, row in PAPER_TABLE1.items()},
        op="<=", threshold=1 + CLOSE_GAP),
    engine.Order(
        "mlp_beats_lm_mlp",
        "Our Adam-trained MLP has a lower test RMSE than the LM-trained fitnet-style MLP (Table II; "
        "values: MLP, LM-MLP in N·m)",
        paper_value=[PAPER_TABLE2[k]["test_rmse"] for k in LEARNERS[:2]], names=LEARNERS[:2]),
    engine.Order(
        "mlp_beats_rbf",
        "Our MLP has a lower test RMSE than the RBF network (Table II; values: MLP, RBF in N·m)",
        paper_value=[PAPER_TABLE2[k]["test_rmse"] for k in LEARNERS[::2]], names=LEARNERS[::2]),
    engine.Choice(
        "rbf_fits_train_best",
        "The RBF network has the lowest training RMSE of the three learners (Table II; that its test "
        "RMSE is nonetheless above our MLP's is the row mlp_beats_rbf)",
        paper_value={k: PAPER_TABLE2[k]["train_rmse"] for k in LEARNERS}, expected="RBF network",
        better="lower"),
    engine.Band(
        "error_level",
        f"The error is moderate, not control-grade: the test NRMSE of the q, q̇ model is about the "
        f"report's (within a factor of {ERROR_FACTOR:g})",
        paper_value=PAPER_TABLE1["q,dq"]["test_nrmse"],
        lo=round(PAPER_TABLE1["q,dq"]["test_nrmse"] / ERROR_FACTOR, 4),
        hi=round(PAPER_TABLE1["q,dq"]["test_nrmse"] * ERROR_FACTOR, 4)),
    engine.Band(
        "cl_arrival_model_is_gravity_comp",
        "Beyond the report: as feedforward in closed loop, the MLP trained on arrival samples acts as "
        f"gravity compensation only (tracking RMSE within {GRAVITY_LIKE:.0%} of PD + G(q_ref); per-seed "
        "ratio arrival / gravity)",
        beyond=True, lo=1 - GRAVITY_LIKE, hi=1 + GRAVITY_LIKE),
    engine.Order(
        "cl_motion_model_tracks_better",
        f"Beyond the report: the network trained on motion samples (q, q̇, q̈) tracks at least "
        f"{MOTION_GAIN:g}× better than the arrival model (tracking RMSE, rad, per seed)",
        beyond=True, names=("PD + motion MLP", "PD + arrival MLP"), relative=True, margin=MOTION_GAIN - 1),
    engine.Threshold(
        "cl_feedforward_matters",
        f"Beyond the report: at this PD bandwidth an exact inverse model is worth having: PD alone "
        f"tracks at least {FF_GAIN:g}× worse than PD + the exact model (RMSE ratio; no learner involved)",
        beyond=True, op=">=", threshold=FF_GAIN),
)
_C = {c.id: c for c in CLAIMS}

STUDY = Study(
    name=NAME,
    title="Inverse dynamics of a 3-DOF haptic wrist with a one-hidden-layer MLP",
    citation="Dynamic System Identification of a Haptic Wrist using ANN (course project report); "
             "shared/seeds/04_haptic_wrist_inverse_dynamics_ann.txt",
    params=Params,
    profiles=PROFILES,
    claims=CLAIMS,
)


# -- data ---------------------------------------------------------------------------------------
def make_targets(P: Params, plant: WristPlant) -> np.ndarray:
    """The paper's desired positions: zero-mean Gaussians scaled by each joint's limits."""
    limits = np.asarray(plant.params.limits)
    return gaussian_targets(P.n_targets, -limits, limits,
                            sigma_fraction=P.sigma_fraction, rng=np.random.default_rng(P.seed))


def make_dataset(P: Params, plant: WristPlant | None = None) -> Dataset:
    """Drive the wrist to each target and log the states (cached under ``data/``)."""
    plant = plant or WristPlant()
    key = {"plant": asdict(plant.params), "n_targets": P.n_targets,
           "sigma_fraction": P.sigma_fraction, "seed": P.seed}
    cache = Cache(P.data_dir or None)
    return cache.dataset(f"{NAME}/wrist", key,
                         lambda: plant.dataset(make_targets(P, plant), seed=P.seed, progress=P.progress),
                         code=(WristPlant, gaussian_targets))  # the key follows their source files


def arrival(ds: Dataset) -> Dataset:
    """The paper's samples: one joint state per target, logged when the robot got there."""
    return ds.select(ds.extras["phase"] == 0)


def motion(ds: Dataset) -> Dataset:
    """Our contrast: one joint state per move, logged at a random instant while moving."""
    return ds.select(ds.extras["phase"] == 1)


def zscore(X: np.ndarray) -> np.ndarray:
    """The paper's eq. 3 over the whole input set (it normalised before splitting)."""
    sd = X.std(axis=0)
    return (X - X.mean(axis=0)) / np.where(sd > 0, sd, 1.0)


@dataclass
class Split:
    train: np.ndarray
    val: np.ndarray
    test: np.ndarray


def split(n: int, P: Params) -> Split:
    return Split(*split_indices(n, tuple(P.split), seed=P.seed))


# -- models -------------------------------------------------------------------------------------
def train_config(P: Params, seed: int) -> TrainConfig:
    return TrainConfig(epochs=P.epochs, batch_size=P.batch_size, lr=P.lr,
                       patience=P.patience or None, seed=seed, progress=P.progress, desc="MLP")


def seeds_of(P: Params) -> list[int]:
    """The seeds of every learner: seed, seed + 1, ..., seed + n_seeds - 1."""
    return [P.seed + k for k in range(P.n_seeds)]


def errors(y, yhat) -> dict:
    return {"rmse": metrics.rmse(y, yhat), "nrmse": metrics.nrmse(y, yhat),
            "rmse_joint": metrics.rmse(y, yhat, axis=0).tolist()}


def _evaluate(model, X, y, s: Split) -> dict:
    return {"train": errors(y[s.train], model.predict(X[s.train])),
            "test": errors(y[s.test], model.predict(X[s.test]))}


def fit_mlp(X, y, s: Split, P: Params, seed: int) -> tuple[MLPRegressor, dict]:
    """The paper's network (hidden ReLU layer, linear output, MSE, Adam, best-validation weights)."""
    model = MLPRegressor(hidden=(P.hidden,), activation="relu", scale_X=False,
                         config=train_config(P, seed), seed=seed)
    model.fit(X[s.train], y[s.train], X[s.val], y[s.val])
    return model, _evaluate(model, X, y, s)


def fit_mlp_seeds(X, y, s: Split, P: Params, seeds) -> list[tuple[MLPRegressor, dict]]:
    """``fit_mlp`` for each of ``seeds``, the seeds trained together in one seed-batched network:
    each seed is initialised, shuffled, early-stopped and restored as its own one-seed fit would
    be (equal to it to float rounding), for little more than the cost of one."""
    model = MLPRegressor(hidden=(P.hidden,), activation="relu", scale_X=False,
                         config=train_config(P, seeds[0]), seeds=list(seeds))
    model.fit(X[s.train], y[s.train], X[s.val], y[s.val])
    return [(m, _evaluate(m, X, y, s)) for m in (model.for_seed(k) for k in seeds)]


def fit_lm_mlp(X, y, s: Split, P: Params, seed: int):
    model = LMMLPRegressor(hidden=P.lm_hidden, max_epochs=P.lm_max_epochs, seed=seed)
    model.fit(X[s.train], y[s.train], X[s.val], y[s.val])
    return model, _evaluate(model, X, y, s)


def fit_rbf(X, y, s: Split, P: Params, seed: int):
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


def run_features(ds: Dataset, P: Params, fit=fit_mlp_seeds, features=FEATURES, models: dict | None = None) -> dict:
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


def run_baselines(ds: Dataset, P: Params, mlp_row: dict) -> dict:
    """Table II: our MLP (from Table I) against the LM-trained MLP and the RBF net, on q and q̇,
    with the same seeds."""
    X = zscore(ds.features(FEATURES["q,dq"]))
    y = ds.tau
    s = split(len(ds), P)
    rows = {LEARNERS[0]: mlp_row}
    for label in LEARNERS[1:]:
        rows[label] = mean_over_seeds([res for _, res in FITS[label](X, y, s, P, seeds_of(P))])
    return rows

# -- the explanation: what the logged effort is made of ------------------------------------------
def effort_decomposition(ds: Dataset, plant: WristPlant) -> dict:
    """How much of the logged effort gravity g(q) alone explains, and how small q̇ is."""
    g = plant.gravity(ds.q)
    resid = ds.tau - g
    var = ((ds.tau - ds.tau.mean(axis=0)) ** 2).sum()
    return {
        "gravity_r2": float(1 - (resid ** 2).sum() / var),
        "rms_effort": float(np.sqrt((ds.tau ** 2).mean())),
        "rms_effort_minus_gravity": float(np.sqrt((resid ** 2).mean())),
        "median_abs_qd": float(np.median(np.abs(ds.qd))),
    }


# -- the scorecard (the claims are declared with PROFILES above) --------------------------------
ONE_SEED = ("One seed only (n_seeds = 1): one training gives no interval over seeds, so a claim about "
            "learned models cannot be decided.")


def _seeds(row: dict, key: str):
    """The per-seed values ``row[key + '_seeds']`` for a claim, or None (so: untestable) with fewer
    than two seeds."""
    vals = row.get(f"{key}_seeds")
    return [float(v) for v in vals] if vals is not None and len(vals) >= 2 else None


def _ratio(a, b):
    """Per-seed a / b (paired: the same seeds on the same split), None if either is None."""
    return None if a is None or b is None else (np.asarray(a, float) / np.asarray(b, float)).tolist()


def _noted(verdict: engine.Verdict, *parts: str) -> engine.Verdict:
    """The verdict with its note (written after the verdict, so it can say why it came out so)."""
    return replace(verdict, note=" ".join(p for p in parts if p))


def learner_verdicts(rows: dict) -> dict[str, engine.Verdict]:
    """The four claims on Table II's learners, evaluated on ``rows`` ({learner: errors with
    ``*_seeds``}): Table II itself, or one level of the noise sweep."""
    per = lambda key, names: {k: _seeds(rows[k], key) for k in names}  # noqa: E731
    return {
        "mlp_beats_lm_mlp": _C["mlp_beats_lm_mlp"].evaluate(per("test_rmse", LEARNERS[:2])),
        "mlp_beats_rbf": _C["mlp_beats_rbf"].evaluate(per("test_rmse", LEARNERS[::2])),
        "rbf_fits_train_best": _C["rbf_fits_train_best"].evaluate(per("train_rmse", LEARNERS)),
        "error_level": _C["error_level"].evaluate(_seeds(rows[LEARNERS[0]], "test_nrmse")),
    }


def paper_claims(t1: dict, t2: dict, decomp: dict, tc: dict) -> list[engine.Verdict]:
    """The report's claims on Tables I and II, as engine verdicts (per seed: ``*_seeds`` lists).

    A note says only what the numbers passed in show: each explanation is given under the
    condition that makes it true (e.g. "at our small error" only when our error is below half
    the report's)."""
    T1 = PAPER_TABLE1
    one = "" if _seeds(t1["q,dq"], "test_rmse") else ONE_SEED
    ratio = lambda tab, a, b: tab[a]["test_rmse"] / tab[b]["test_rmse"]  # noqa: E731  (of the means)
    test = {f: _seeds(t1[f], "test_rmse") for f in FEATURES}
    arr = decomp["arrival"]
    small = lambda f: t1[f]["test_nrmse"] < T1[f]["test_nrmse"] / 2  # noqa: E731  (far below the report's)
    out = []

    o_q = ratio(t1, "q", "q,dq")
    v = _C["q_alone_suffices"].evaluate(_ratio(test["q"], test["q,dq"]))
    diff = t1["q"]["test_rmse"] - t1["q,dq"]["test_rmse"]
    out.append(_noted(
        v, one,
        f"Samples are logged on arrival: median |q̇| is {arr['median_abs_qd']:.2g} rad/s and the plant's G(q) "
        f"alone explains R² = {arr['gravity_r2']:.4f} of the effort. Sampled during motion, q alone is "
        f"{ratio(tc['motion'], 'q', 'q,dq,ddq'):.1f}× and q, q̇ {ratio(tc['motion'], 'q,dq', 'q,dq,ddq'):.1f}× "
        "the error of q, q̇, q̈ (Table S1).",
        "" if v.verdict in ("holds", "untestable") else
        (f"Here q alone is {'better' if o_q < 1 else 'worse'} by {abs(1 - o_q):.1%} (ratio of the means); "
         + ("at our error floor " if small("q,dq") else "")
         + f"that is {abs(diff):.2g} N·m (test NRMSE {t1['q']['test_nrmse']:.4f} vs {t1['q,dq']['test_nrmse']:.4f}; "
         f"the paper's differ by {T1['q']['test_nrmse'] - T1['q,dq']['test_nrmse']:.4f}).")))

    v = _C["dq_alone_worse"].evaluate({"dq / q,dq": _ratio(test["dq"], test["q,dq"]),
                                       "dq / q": _ratio(test["dq"], test["q"])})
    out.append(_noted(
        v, one, f"q̇ alone has {ratio(t1, 'dq', 'q,dq'):.2f}× the test error of q, q̇ (ratio of the means).",
        f"At arrival G(q) explains R² = {arr['gravity_r2']:.4f} of the effort and median |q̇| is "
        f"{arr['median_abs_qd']:.2g} rad/s: q̇ carries little information about it."
        if v.holds and arr["gravity_r2"] >= 0.9 else ""))

    v = _C["no_overfitting"].evaluate({f: _ratio(test[f], _seeds(t1[f], "train_rmse")) for f in FEATURES})
    gap, worst = max((t1[f]["test_rmse"] / t1[f]["train_rmse"], f) for f in FEATURES)
    out.append(_noted(
        v, one,
        "" if v.verdict in ("holds", "untestable") else
        (f"The largest gap is for {worst}: train {t1[worst]['train_rmse']:.2g} vs test "
         f"{t1[worst]['test_rmse']:.2g} N·m (test NRMSE {t1[worst]['test_nrmse']:.3g}, the paper's "
         f"{T1[worst]['test_nrmse']:.3g})"
         + ("; at our small error a small absolute gap is a large ratio." if small(worst) else "."))))

    lv = learner_verdicts(t2)
    mlp, lm, rbf = (t2[k] for k in LEARNERS)
    v = lv["mlp_beats_lm_mlp"]
    out.append(_noted(
        v, one,
        f"On our noise-free effort the second-order LM fit reaches a test RMSE {mlp['test_rmse'] / lm['test_rmse']:.1f}× "
        "lower than first-order Adam's (both stopped on the validation loss); the report's numbers came from "
        "a real wrist's data." if lm["test_rmse"] < mlp["test_rmse"] and v.verdict != "untestable" else ""))
    out.append(_noted(lv["mlp_beats_rbf"], one))
    v = lv["rbf_fits_train_best"]
    out.append(_noted(
        v, one,
        "Training RMSE (N·m): " + ", ".join(f"{k} {t2[k]['train_rmse']:.2g}" for k in LEARNERS) + "."))
    v = lv["error_level"]
    o_nrmse, p_nrmse = t1["q,dq"]["test_nrmse"], T1["q,dq"]["test_nrmse"]
    below = [k for k in LEARNERS if t2[k]["test_nrmse"] < p_nrmse / ERROR_FACTOR]
    out.append(_noted(
        v, one,
        "" if v.verdict in ("holds", "partial", "untestable") else
        "Our test NRMSE is more than twice the report's." if o_nrmse > ERROR_FACTOR * p_nrmse else
        (f"Our effort at arrival is the plant's G(q) to {arr['rms_effort_minus_gravity']:.2g} N·m RMS: the smooth "
         "friction model vanishes at rest and the simulation has no sensor noise, stiction or backlash, so "
         + ("every learner gets" if len(below) == len(LEARNERS) else "the MLP gets")
         + " below half the report's error. The report's floor comes from its real wrist and data, which we "
         "do not model (§8 adds sensor noise).")))
    return out


def claims(t1: dict, t2: dict, decomp: dict, tc: dict, cl: dict) -> list[engine.Verdict]:
    """Every declared claim's verdict, in CLAIMS' order: the report's, then the closed loop's."""
    return paper_claims(t1, t2, decomp, tc) + closed_loop_claims(cl)

# -- notebook plumbing: logs, tables and figures (seeding: trainer.reproducible) ----------------
def save_json_log(ds: Dataset, P: Params):
    """The data set as a JSON log like the report's ``ID-data.json`` (next to the cache)."""
    folder = Cache(P.data_dir or None).root / NAME
    folder.mkdir(parents=True, exist_ok=True)
    return ds.to_json(folder / f"ID-data_{P.n_targets}_seed{P.seed}.json")


def describe_plant(plant: WristPlant) -> str:
    """A Markdown table of the wrist's joints (limits, friction) for the notebook."""
    p = plant.params
    rows = [(f"joint {i + 1}", f"{np.degrees(lo):.0f}° … {np.degrees(hi):.0f}°", f"{b:.3g}", f"{fc:.3g}")
            for i, (lo, hi, b, fc) in enumerate(zip(-np.asarray(p.limits), p.limits, p.b, p.fc))]
    from ..results import markdown_table

    return markdown_table(("joint", "limits", "viscous b (N·m·s/rad)", "Coulomb Fc (N·m)"), rows)


def table1_rows(t1: dict, P: Params):
    header = ("metric",) + tuple(t1)
    rows = []
    for part in ("train", "test"):
        for m in ("rmse", "nrmse"):
            label = f"{'Training' if part == 'train' else 'Testing'} {m.upper()}"
            rows.append((label,) + tuple(t1[f][f"{part}_{m}"] for f in t1))
    if P.n_seeds > 1:
        rows.append(("Testing RMSE std over seeds",) + tuple(t1[f]["test_rmse_std"] for f in t1))
    return header, rows


def table2_rows(t2: dict):
    header = ("metric",) + tuple(t2)
    rows = [(f"{'Training' if part == 'train' else 'Testing'} RMSE",) + tuple(t2[k][f"{part}_rmse"] for k in t2)
            for part in ("train", "test")]
    return header, rows


def contrast(ds_arrival: Dataset, ds_motion: Dataset, P: Params, t1: dict,
             models: dict | None = None) -> dict:
    """Table S1's numbers: each CONTRAST feature set at arrival (reusing Table I) and in motion.

    models: if a dict is given, the first seed's model of each motion feature set goes into it
    (see ``run_features``).
    """
    at_arrival = {k: t1[k] for k in CONTRAST if k in t1}
    at_arrival.update(run_features(ds_arrival, P, features={k: v for k, v in CONTRAST.items() if k not in t1}))
    return {"arrival": at_arrival, "motion": run_features(ds_motion, P, features=CONTRAST, models=models)}


def contrast_rows(tc: dict, decomp: dict):
    header = (("samples",) + tuple(f"test RMSE {k} (N·m)" for k in CONTRAST)
              + ("median |q̇| (rad/s)", "R² of effort by G(q)"))
    rows = []
    for label, key in (("at arrival (paper)", "arrival"), ("during motion", "motion")):
        rows.append((label,) + tuple(tc[key][k]["test_rmse"] for k in CONTRAST)
                    + (decomp[key]["median_abs_qd"], decomp[key]["gravity_r2"]))
    return header, rows


def _bars(groups, tab, title):
    from .. import plots

    series = {"training": [tab[g]["train_rmse"] for g in groups], "testing": [tab[g]["test_rmse"] for g in groups]}
    errors = {"training": [tab[g].get("train_rmse_std", 0.0) for g in groups],
              "testing": [tab[g].get("test_rmse_std", 0.0) for g in groups]}
    return plots.grouped_bars(groups, series, "RMSE over all joints (N·m)", title, errors)


def plot_table1(t1: dict):
    return _bars(list(t1), t1, "Fig. 3: RMSE by input features (mean ± std over seeds)")


def plot_table2(t2: dict):
    return _bars(list(t2), t2, "Fig. 4: our MLP vs LM-trained MLP vs RBF network")


def plot_dataset(ds: Dataset, plant: WristPlant):
    """Targets, reached positions, logged velocities and efforts, per joint."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.1))
    p = plant.params
    for j in range(3):
        axes[0].hist(np.degrees(ds.q[:, j]), bins=40, histtype="step", label=f"joint {j + 1}")
        axes[1].hist(ds.qd[:, j], bins=40, histtype="step", label=f"joint {j + 1}")
        axes[2].hist(ds.tau[:, j], bins=40, histtype="step", label=f"joint {j + 1}")
    for j in range(3):
        for sign in (-1, 1):
            axes[0].axvline(sign * np.degrees(p.limits[j]), color=f"C{j}", ls=":", lw=0.8)
    axes[0].set_xlabel("logged position q (deg); dotted: limits")
    axes[1].set_xlabel("logged velocity q̇ (rad/s)")
    axes[2].set_xlabel("logged effort τ (N·m)")
    for ax in axes:
        ax.set_ylabel("samples")
        ax.legend(frameon=False, fontsize=8)
    fig.suptitle(f"The data set: {len(ds)} joint states logged on arrival at Gaussian targets")
    fig.tight_layout()
    return fig


def plot_explanation(ds_arrival: Dataset, ds_motion: Dataset, plant: WristPlant):
    """Effort against the plant's gravity torque G(q), at arrival and during motion."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharex=True, sharey=True)
    for ax, (label, d) in zip(axes, (("at arrival (the paper's samples)", ds_arrival),
                                     ("during motion", ds_motion))):
        g = plant.gravity(d.q)
        for j in range(3):
            ax.scatter(g[:, j], d.tau[:, j], s=3, alpha=0.4, label=f"joint {j + 1}",
                       rasterized=True)  # thousands of points: a bitmap inside the PDF, not vectors
        lim = np.abs(np.concatenate([g.ravel(), d.tau.ravel()])).max() * 1.05
        ax.plot([-lim, lim], [-lim, lim], "k--", lw=0.8, label="τ = G(q)")
        ax.set_title(label)
        ax.set_xlabel("gravity torque G(q) of the plant (N·m)")
    axes[0].set_ylabel("logged effort τ (N·m)")
    axes[0].legend(frameon=False, fontsize=8, markerscale=3)
    fig.suptitle("At arrival the logged effort is the gravity torque G(q); during motion it is not")
    fig.tight_layout()
    return fig


# == beyond the report (1): the learned models as feedforward in closed loop =====================
# The arrival model is Table I's network, (q, q̇) in; the motion model is Table S1's (q, q̇, q̈)
# network trained on the motion samples: in motion eq. 1 needs q̈ (Table S1: q, q̇ alone leave
# several times the error), and a feedforward has q̈_ref for free.
# A third, diagnostic row: Table I's q-alone network (a learned G(q); it never sees q̇).
# (samples, Table I / S1 feature-set name) of each learned feedforward.
TRACK_MODELS = {"arrival": ("arrival", "q,dq"), "arrival_q": ("arrival", "q"), "motion": ("motion", "q,dq,ddq")}
CONTROLLERS = {  # id: label; every row is the same PD loop with a different feedforward
    "pd": "PD alone",
    "pd_gravity": "PD + G(q_ref) (plant's gravity)",
    "pd_arrival_mlp": "PD + MLP trained at arrival (q, q̇)",
    "pd_arrival_q_mlp": "PD + MLP trained at arrival (q alone)",
    "pd_motion_mlp": "PD + MLP trained in motion (q, q̇, q̈)",
    "pd_exact": "PD + exact model (rigid body + friction)",
}


def _stream(P: Params, *key: int) -> np.random.Generator:
    """A random stream of its own for each use (the targets take ``default_rng(seed)`` itself: an
    effort noise drawn from that same stream would equal the targets, i.e. be a function of q)."""
    return np.random.default_rng(np.random.SeedSequence(P.seed, spawn_key=(4,) + key))


def periodic_derivative(x: np.ndarray, period: float) -> np.ndarray:
    """d/dt of samples (N, n) covering one period uniformly (no end point), by FFT: exact for
    the band-limited periodic signals of ``smooth_random``."""
    N = x.shape[0]
    k = np.fft.rfftfreq(N, d=period / N)
    return np.fft.irfft(np.fft.rfft(x, axis=0) * (2j * np.pi * k)[:, None], n=N, axis=0)


def reference_trajectory(P: Params, plant: WristPlant) -> Trajectory:
    """A smooth random joint trajectory (periodic, band-limited) at ±track_amplitude·limit."""
    dt = plant.params.dt
    N = int(round(P.track_duration / dt))
    t = np.arange(N) * dt
    f = smooth_random(t, P.track_wavelength, length=N * dt, n_channels=3, rng=_stream(P, 1))
    q = scale_to(f, 1.0) * P.track_amplitude * np.asarray(plant.params.limits)
    qd = periodic_derivative(q, N * dt)
    return Trajectory(t=t, q=q, qd=qd, qdd=periodic_derivative(qd, N * dt))


def tracking_gains(P: Params, plant: WristPlant):
    """PD gains from the physics: each joint as its mass-matrix diagonal at q = 0, placed at
    ω = track_bandwidth rad/s, critically damped (kp = M_jj·ω², kd = 2·M_jj·ω)."""
    return control.pd_gains(np.diag(plant.mass_matrix(np.zeros(3))), P.track_bandwidth)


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


def fit_feedforward(ds: Dataset, cols, P: Params, seed: int | None = None) -> tuple[Feedforward, dict]:
    """Train the paper's MLP on ``cols`` of ``ds`` exactly as Table I does (same z-score, split
    and seed), keeping the z-score so the model can be fed a reference trajectory."""
    X = zscore(ds.features(tuple(cols)))
    model, res = fit_mlp(X, ds.tau, split(len(ds), P), P, P.seed if seed is None else seed)
    return feedforward(model, ds, cols), res


def _as_list(model) -> list:
    return list(model) if isinstance(model, (list, tuple)) else [model]


def closed_loop(ds_arrival: Dataset, ds_motion: Dataset, P: Params, plant: WristPlant,
                models: dict | None = None):
    """Track the reference with each controller of CONTROLLERS on the wrist (friction acting).

    models: {"arrival": {feature set: [model per seed]}, "motion": {...}} as filled by
    ``run_features`` / ``contrast`` (the networks of Tables I and S1; a single model is one seed);
    a missing one is trained here, one per seed of ``seeds_of(P)``. Each learned controller is run
    once per seed.

    Returns (metrics, runs): metrics = {gains, reference peaks, per controller: rmse_joint (3,)
    rad, rmse rad, max_abs_tau (3,) N·m, ff_rmse (feedforward's RMS distance to the exact model's
    torques, N·m); the learned ones as means over seeds (max_abs_tau the max), with rmse_seeds and
    ff_rmse_seeds}; runs = {controller: control.Tracking of the first seed} for the figure.
    """
    ref = reference_trajectory(P, plant)
    kp, kd = tracking_gains(P, plant)
    exact = plant.model_torque(ref.q, ref.qd, ref.qdd)
    ff = {"pd": [np.zeros_like(exact)], "pd_gravity": [plant.gravity(ref.q)], "pd_exact": [exact]}
    data = {"arrival": ds_arrival, "motion": ds_motion}
    learned = []
    for key, (samples, name) in TRACK_MODELS.items():
        cols = (FEATURES | CONTRAST)[name]
        given = (models or {}).get(samples, {}).get(name)
        nets = ([feedforward(m, data[samples], cols) for m in _as_list(given)] if given is not None
                else [fit_feedforward(data[samples], cols, P, seed)[0] for seed in seeds_of(P)])
        ff[f"pd_{key}_mlp"] = [net.torque(ref) for net in nets]
        learned.append(f"pd_{key}_mlp")
    tracks = {}
    with plant.torque_session() as session:
        for key in CONTROLLERS:
            tracks[key] = [control.track(session, ref.q, ref.qd, kp, kd, f) for f in ff[key]]
    out = {"bandwidth": P.track_bandwidth, "kp": kp.tolist(), "kd": kd.tolist(),
           "reference": {"peak_abs_q": np.abs(ref.q).max(axis=0).tolist(),
                         "peak_abs_qd": np.abs(ref.qd).max(axis=0).tolist(),
                         "peak_abs_qdd": np.abs(ref.qdd).max(axis=0).tolist()},
           "controllers": {}}
    for key, rs in tracks.items():
        rmse = [float(r.rmse()) for r in rs]
        off = [float(np.sqrt(np.mean((f - exact) ** 2))) for f in ff[key]]
        row = {"rmse_joint": np.mean([r.rmse_joint() for r in rs], axis=0).tolist(), "rmse": float(np.mean(rmse)),
               "max_abs_tau": np.max([np.abs(r.tau).max(axis=0) for r in rs], axis=0).tolist(),
               "ff_rmse": float(np.mean(off))}
        if key in learned:
            row.update(rmse_seeds=rmse, ff_rmse_seeds=off)
        out["controllers"][key] = row
    return out, {key: rs[0] for key, rs in tracks.items()}


def closed_loop_rows(cl: dict):
    header = ("controller", "RMSE joint 1 (mrad)", "RMSE joint 2 (mrad)", "RMSE joint 3 (mrad)",
              "RMSE all (mrad)", "feedforward RMS off exact (N·m)", "peak |τ| (N·m)")
    rows = [(CONTROLLERS[k],) + tuple(1e3 * v for v in c["rmse_joint"]) + (1e3 * c["rmse"], c["ff_rmse"],
                                                                          max(c["max_abs_tau"]))
            for k, c in cl["controllers"].items()]
    return header, rows


def plot_closed_loop(cl: dict, runs: dict, dt: float):
    """Tracking error of joint 1 over time, and the RMSE per joint (log scale), per controller."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11.5, 3.8), gridspec_kw={"width_ratios": [1.3, 1]})
    for i, (key, r) in enumerate(runs.items()):
        t = np.arange(len(r.q)) * dt
        axes[0].plot(t, 1e3 * r.error[:, 0], lw=0.9, color=f"C{i}", label=CONTROLLERS[key])
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel("joint 1 error q − q_ref (mrad)")
    axes[0].set_title("Tracking error, joint 1 (roll)")
    axes[0].legend(frameon=False, fontsize=7)
    width = 0.8 / len(runs)
    for i, key in enumerate(runs):
        vals = 1e3 * np.asarray(cl["controllers"][key]["rmse_joint"])
        axes[1].bar(np.arange(3) + (i - (len(runs) - 1) / 2) * width, vals, width, color=f"C{i}")
    axes[1].set_yscale("log")
    axes[1].set_xticks(range(3), ["joint 1", "joint 2", "joint 3"])
    axes[1].set_ylabel("tracking RMSE (mrad, log)")
    axes[1].set_title("Tracking RMSE per joint")
    fig.suptitle(f"Fig. S2: PD (ω = {cl['bandwidth']:g} rad/s) with each feedforward, on the wrist "
                 "with friction")
    fig.tight_layout()
    return fig


def closed_loop_claims(cl: dict) -> list[engine.Verdict]:
    """The rows beyond the report (it has no closed-loop test): per seed of the learned models."""
    c = cl["controllers"]
    rm = {k: v["rmse"] for k, v in c.items()}
    seeds = lambda key: _seeds(c[key], "rmse")  # noqa: E731
    one = "" if seeds("pd_arrival_mlp") else ONE_SEED
    out = []
    ratio = rm["pd_arrival_mlp"] / rm["pd_gravity"]
    arr = seeds("pd_arrival_mlp")
    v = _C["cl_arrival_model_is_gravity_comp"].evaluate(
        None if arr is None else (np.asarray(arr) / rm["pd_gravity"]).tolist())
    out.append(_noted(
        v, one,
        f"Tracking RMSE over all joints (learned rows: mean over seeds): PD + G {1e3 * rm['pd_gravity']:.3g} mrad, "
        f"PD + arrival MLP {1e3 * rm['pd_arrival_mlp']:.3g} mrad, PD alone {1e3 * rm['pd']:.3g} mrad; Table I's "
        f"q-alone network gives {1e3 * rm['pd_arrival_q_mlp']:.3g} mrad "
        f"({rm['pd_arrival_q_mlp'] / rm['pd_gravity']:.3g}× PD + G).",
        "" if v.verdict != "fails" else
        ("The arrival model does worse than gravity compensation: fed q̇_ref far outside the "
         "|q̇| < 0.01 rad/s it was trained on, it extrapolates."
         if ratio > 1 else "The arrival model does better than gravity compensation alone.")))
    v = _C["cl_motion_model_tracks_better"].evaluate({"PD + motion MLP": seeds("pd_motion_mlp"),
                                                      "PD + arrival MLP": arr})
    out.append(_noted(
        v, one,
        f"PD + motion MLP {1e3 * rm['pd_motion_mlp']:.3g} mrad vs PD + G(q_ref) {1e3 * rm['pd_gravity']:.3g} mrad "
        f"and PD + exact model {1e3 * rm['pd_exact']:.3g} mrad; its feedforward is "
        f"{c['pd_motion_mlp']['ff_rmse']:.2g} N·m RMS off the exact torques (arrival model: "
        f"{c['pd_arrival_mlp']['ff_rmse']:.2g})."))
    out.append(_C["cl_feedforward_matters"].evaluate(
        rm["pd"] / rm["pd_exact"],
        note=f"PD alone {1e3 * rm['pd']:.3g} mrad, PD + exact model {1e3 * rm['pd_exact']:.3g} mrad "
             f"(gains kp = {', '.join(f'{v:.3g}' for v in cl['kp'])} N·m/rad)."))
    return out


# == beyond the report (2): how much sensor noise gives the report's numbers =====================
def noise_sweep(ds: Dataset, P: Params, plant: WristPlant) -> dict:
    """Table II's three learners (the seeds of ``seeds_of(P)``) on the arrival samples as measured
    through the sensor model: encoder of noise_counts_per_rev, effort noise at each level of
    noise_effort_std (one noise draw per level, shared by the seeds).

    Returns {counts_per_rev, effort_noise_std (list), seeds, levels: [{learner: mean_over_seeds'
    errors (against the noisy effort, as the report measured, with ``*_seeds``) and
    test_rmse_clean (against the noise-free effort; and its ``_seeds``)}]}.
    """
    s = split(len(ds), P)
    levels = []
    for i, std in enumerate(P.noise_effort_std):
        dm = plant.measure(ds, P.noise_counts_per_rev, std, _stream(P, 2, i))
        X = zscore(dm.features(FEATURES["q,dq"]))
        row = {}
        for label in LEARNERS:
            fits = FITS[label](X, dm.tau, s, P, seeds_of(P))
            clean = [metrics.rmse(ds.tau[s.test], model.predict(X[s.test])) for model, _ in fits]
            row[label] = {**mean_over_seeds([res for _, res in fits]),
                          "test_rmse_clean": float(np.mean(clean)), "test_rmse_clean_seeds": clean}
        levels.append(row)
    return {"counts_per_rev": P.noise_counts_per_rev, "effort_noise_std": list(P.noise_effort_std),
            "seeds": seeds_of(P), "levels": levels}


NOISE_CRITERIA = ("error_level", "mlp_beats_lm_mlp", "mlp_beats_rbf", "rbf_fits_train_best")


def noise_verdicts(sweep: dict) -> dict[str, list[str]]:
    """The verdict level of each of the scorecard's four learner claims (``learner_verdicts``, the
    same declared tests) at each noise level: {criterion: [level per noise level]}."""
    out = {k: [] for k in NOISE_CRITERIA}
    for row in sweep["levels"]:
        lv = learner_verdicts(row)
        for k in NOISE_CRITERIA:
            out[k].append(lv[k].verdict)
    return out


def noise_summary(sweep: dict) -> dict:
    """Where each criterion of ``noise_verdicts`` holds: {criterion: [noise levels], "all": [levels
    where all four hold], "untestable": [levels where one cannot be decided]} (numbers only, for
    results.json's metrics)."""
    verdicts, stds = noise_verdicts(sweep), sweep["effort_noise_std"]
    out = {k: [x for x, v in zip(stds, verdicts[k]) if v == "holds"] for k in NOISE_CRITERIA}
    out["all"] = [x for i, x in enumerate(stds) if all(verdicts[k][i] == "holds" for k in NOISE_CRITERIA)]
    out["untestable"] = [x for i, x in enumerate(stds) if any(verdicts[k][i] == "untestable" for k in NOISE_CRITERIA)]
    return out


def noise_verdict(summary: dict) -> str:
    """One sentence a criterion: at which noise levels it holds (across the seed interval)."""
    def levels(k):
        v = summary[k]
        return ", ".join(f"{x:g}" for x in v) + " N·m" if v else "no level of the grid"
    text = (f"Where the scorecard's tests hold on the noisy effort (across the seed interval): report's error "
            f"level (test NRMSE within ×{ERROR_FACTOR:g} of 0.1466): {levels('error_level')}. "
            f"MLP beats LM-MLP: {levels('mlp_beats_lm_mlp')}; MLP beats RBF: {levels('mlp_beats_rbf')}; "
            f"RBF lowest training RMSE: {levels('rbf_fits_train_best')}. All four together: {levels('all')}.")
    if summary["untestable"]:
        text += f" Undecided at {levels('untestable')}" + (f": {ONE_SEED}" if not any(
            summary[k] for k in NOISE_CRITERIA) else " (a claim there is untestable).")
    return text


def noise_rows(sweep: dict):
    header = (("effort noise std (N·m)",) + tuple(f"test NRMSE {k}" for k in LEARNERS)
              + tuple(f"train / test RMSE {k} (N·m)" for k in LEARNERS))
    rows = [(std,) + tuple(row[k]["test_nrmse"] for k in LEARNERS)
            + tuple(f"{row[k]['train_rmse']:.4g} / {row[k]['test_rmse']:.4g}" for k in LEARNERS)
            for std, row in zip(sweep["effort_noise_std"], sweep["levels"])]
    return header, rows


def plot_noise(sweep: dict, t2: dict, summary: dict):
    """Test NRMSE and RMSE of the three learners against the effort noise (report's values marked),
    and the test RMSE over the noise std, where the ranking shows."""
    import matplotlib.pyplot as plt

    std = np.asarray(sweep["effort_noise_std"])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.0))
    for i, label in enumerate(LEARNERS):
        nrmse = [row[label]["test_nrmse"] for row in sweep["levels"]]
        rmse = np.array([row[label]["test_rmse"] for row in sweep["levels"]])
        style = dict(color=f"C{i}", marker="os^"[i], ms=7 - 1.5 * i, label=label)
        axes[0].plot(std, nrmse, "-", **style)
        axes[1].plot(std, rmse, "-", **style)
        axes[2].plot(std, rmse / std, "-", **style)
        axes[0].axhline(t2[label]["test_nrmse"], color=f"C{i}", ls=":", lw=0.8)
        axes[1].axhline(PAPER_TABLE2[label]["test_rmse"], color=f"C{i}", ls="--", lw=0.8)
    axes[0].axhline(PAPER_TABLE1["q,dq"]["test_nrmse"], color="k", ls="--", lw=1.2,
                    label=f"report: {PAPER_TABLE1['q,dq']['test_nrmse']}")
    axes[0].set_ylabel("test NRMSE (against the noisy effort)")
    axes[0].set_title(f"dotted: ideal sensors (Table II); encoder {sweep['counts_per_rev']} counts/rev",
                      fontsize=9)
    axes[1].set_ylabel("test RMSE (N·m)")
    axes[1].set_title("dashed: the report's Table II test RMSE, same colours", fontsize=9)
    axes[2].set_ylabel("test RMSE / effort noise std")
    axes[2].set_title("the ranking: lower is better (1 = the noise floor)", fontsize=9)
    for k, ax in enumerate(axes):
        ax.set_xscale("log")
        if k < 2:
            ax.set_yscale("log")
        ax.set_xlabel("effort noise std (N·m)")
        ax.legend(frameon=False, fontsize=8)

    def at(key):
        v = summary[key]
        return ", ".join(f"{x:g}" for x in v) + " N·m" if v else "no level of the grid"

    fig.suptitle(f"Fig. S3: sensor noise vs the report — its error level at {at('error_level')}; "
                 f"that level with its whole ranking (MLP best on test, RBF best on train) at {at('all')}")
    fig.tight_layout()
    return fig
