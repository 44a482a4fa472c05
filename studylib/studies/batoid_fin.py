"""Study 02: a DNN inverse model of a batoid-inspired soft fin, validated by replay and DTW.

Paper: "DNN-based Predictive model for a Batoid-inspired Soft Robot"
(``shared/seeds/02_batoid_soft_robot_dnn.txt``). A servo flaps a soft fin through sequences of 41
angle commands; a load cell logs the six F/T channels at 120 Hz (29 samples a flap). A network
maps each flap's 29×6 F/T window to the commanded angular velocity ω (eq. 2): an MLP on the
flattened window and an LSTM on the sequence, MAE loss, Adam, early stopping (patience 30).
Predicted ω are integrated into angles (eq. 2) and corrected by eq. 10, replayed on the robot,
and the achieved F/T compared with the target by DTW (eq. 11-12).

Everything the notebook computes lives here, so it is tested: commands, data set, filtering and
eq. 3, the models (``n_seeds`` seeds each) and the layer sweep, the counted training cost, eq. 10
and its per-seed summary, the validation groups and their DTW errors, and the declared claims
(:data:`CLAIMS`, evaluated by :mod:`studylib.claims`).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from functools import partial

import numpy as np

from .. import claims as claims_engine
from .. import metrics, parallel
from ..cache import Cache
from ..dataset import Episodes, Windows
from ..learners import LSTMRegressor, MLPRegressor
from ..params import ParameterError, StudyParams, bounded
from ..plants.fin import CHANNELS, UNITS, FinParams, FinPlant
from ..signals import fft_lowpass
from ..trainer import TrainConfig
from . import Study

NAME = "02_batoid_fin"
REST = 90.0                 # deg: the flapper's horizontal rest, and every sequence's last command
LOWER, UPPER = (60, 85), (95, 120)   # deg: the alternating bounds of section II.B
ANGLE_LIMITS = (60.0, 120.0)         # deg: the clip of eq. 10
PAPER_MLP_PARAMETERS = 47_901


@dataclass(frozen=True)
class Params(StudyParams):
    n_experiments: int = bounded(3, 1000)          # experiments (paper: 10), one tank session each
    seqs_per_experiment: int = bounded(1, 1000)    # input sequences an experiment (paper: 10)
    n_flaps: int = bounded(3, 1000)                # commands a sequence (paper: 41, the last always 90°)
    flap_samples: int = bounded(4, 1000)           # F/T samples a flap at 120 Hz (paper: ~29); T = flap_samples/120 s
    pause_s: float = bounded(0.0, 600.0)           # rest between sequences (paper: 5 s)
    split: tuple[int, ...] = bounded(1, 1000, length=3)  # experiments to train / validate / test (paper: 6/2/2)
    cutoff_hz: float = bounded(0.0, 60.0, lo_open=True, hi_open=True)  # FFT low-pass cut-off (paper: 30 Hz)
    hidden: int = bounded(1, 10_000)               # units a hidden layer, MLP and LSTM (paper: 100)
    mlp_layers: int = bounded(1, 200)              # hidden layers of the chosen MLP (paper: 174-100-100-100-100-1, i.e. 4)
    lstm_layers: int = bounded(1, 200)             # LSTM layers of the compared LSTM (paper: not stated)
    epochs: int = bounded(1, 100_000)              # maximum epochs (paper: not stated; early stopping decides)
    patience: int = bounded(1, 100_000)            # early-stopping patience (paper: 30)
    batch_size: int = bounded(1, 100_000)          # paper: not stated (Keras' default 32)
    lr: float = bounded(0.0, 10.0, lo_open=True)   # Adam learning rate (paper: not stated; Adam's default 1e-3)
    sweep_mlp: tuple[int, ...] = bounded(1, 200)   # MLP hidden-layer counts of Fig. 4 (paper: up to 50)
    sweep_lstm: tuple[int, ...] = bounded(1, 200)  # LSTM layer counts of Fig. 4
    sweep_epochs: int = bounded(1, 100_000)        # maximum epochs of each sweep training
    n_repeats: int = bounded(1, 1000)              # tests of each validation group (paper: 10)
    dtw_radius: int = bounded(1, 10_000)           # fastdtw radius (beside eq. 12's exact DTW, as a check)
    n_seeds: int = bounded(2, 100)                 # training seeds of each compared model (paper: not stated)
    sweep_seeds: int = bounded(1, 100)             # training seeds of each layer-sweep cell

    def check(self):
        if sum(self.split) != self.n_experiments:
            raise ParameterError(f"parameter 'split' must be three experiment counts summing to "
                                 f"n_experiments = {self.n_experiments}, got {self.split}")
        for name in ("sweep_mlp", "sweep_lstm"):
            v = getattr(self, name)
            if len(v) < 2 or list(v) != sorted(set(v)):
                raise ParameterError(f"parameter {name!r} must be at least two increasing layer counts, got {v}")


PROFILES = {
    "ci": dict(n_experiments=5, seqs_per_experiment=2, n_flaps=11, pause_s=0.5, split=(3, 1, 1), epochs=25,
               patience=10, sweep_mlp=(1, 4), sweep_lstm=(1, 2), sweep_epochs=3, n_repeats=2, n_seeds=2,
               progress=False),
    "paper": dict(epochs=1000, sweep_seeds=3, sweep_mlp=(1, 2, 3, 4, 5, 6, 8, 10, 15, 20, 30, 40, 50),
                  sweep_lstm=(1, 2, 3, 4, 5, 6, 8, 10), sweep_epochs=1000),
}


# -- commands (section II.B, eqs. 1-2) ----------------------------------------------------------
def flap_period(P: Params, plant: FinPlant | None = None) -> float:
    """T of eq. 2, s: one flap lasts ``flap_samples`` sensor samples."""
    return P.flap_samples / (plant or FinPlant()).params.fs


def command_sequences(n: int, n_flaps: int, rng: np.random.Generator) -> np.ndarray:
    """(n, n_flaps) integer angles, deg: upper bound [95, 120], lower [60, 85] alternately
    (upper first, as eq. 1), the last always 90°."""
    theta = np.empty((n, n_flaps))
    for k in range(n_flaps - 1):
        lo, hi = UPPER if k % 2 == 0 else LOWER
        theta[:, k] = rng.integers(lo, hi + 1, n)
    theta[:, -1] = REST
    return theta


def angular_velocity(theta: np.ndarray, T: float) -> np.ndarray:
    """Eq. 2: ω_t = (θ_{t+1} − θ_t) / T, deg/s, each sequence starting from the 90° rest."""
    theta = np.atleast_2d(theta)
    prev = np.concatenate([np.full((theta.shape[0], 1), REST), theta[:, :-1]], axis=1)
    return (theta - prev) / T


# -- data (sections III, IV.A) --------------------------------------------------------------------
def _run_experiment(job):
    """One experiment (a tank session, its own seed): its command sequences on the plant."""
    plant_params, theta, omega, flap_samples, seed, pause_s, progress = job
    run = FinPlant(FinParams(**plant_params)).dataset(theta, omega, flap_samples, seed=seed, pause_s=pause_s,
                                                      progress=progress, desc=f"experiment seed {seed}")
    return {"ft": run.ft, "ft_clean": run.ft_clean, "theta": run.theta, "t": run.t}


def make_episodes(P: Params, plant: FinPlant | None = None) -> Episodes:
    """All sequences of all experiments as Episodes (raw F/T), cached in ``data/``; the
    experiments run through ``studylib.parallel.map`` (one task each)."""
    plant = plant or FinPlant()
    T = flap_period(P, plant)
    rng = np.random.default_rng(P.seed)
    theta = command_sequences(P.n_experiments * P.seqs_per_experiment, P.n_flaps, rng)
    omega = angular_velocity(theta, T)
    key = {"plant": asdict(plant.params), "n_experiments": P.n_experiments, "seqs": P.seqs_per_experiment,
           "n_flaps": P.n_flaps, "flap_samples": P.flap_samples, "pause_s": P.pause_s, "seed": P.seed}

    def make():
        s = P.seqs_per_experiment
        jobs = [(asdict(plant.params), theta[e * s:(e + 1) * s], omega[e * s:(e + 1) * s], P.flap_samples,
                 1000 * P.seed + e, P.pause_s, False) for e in range(P.n_experiments)]
        runs = parallel.map(_run_experiment, jobs, desc="experiments")
        ep = Episodes(signals=np.concatenate([r["ft"] for r in runs]), t=runs[0]["t"], commands=theta,
                      labels=omega, groups=np.repeat(np.arange(P.n_experiments), s), channels=CHANNELS,
                      extras={"ft_clean": np.concatenate([r["ft_clean"] for r in runs]),
                              "theta_measured": np.concatenate([r["theta"] for r in runs])},
                      meta={"units": list(UNITS), "T_s": T})
        return ep.to_arrays()

    return Episodes.from_arrays(Cache(P.data_dir or None).get_or_make(f"{NAME}/episodes", key, make,
                                                                      code=FinPlant))


def lowpass(ep: Episodes, P: Params, fs: float = 120.0) -> Episodes:
    """The paper's FFT low-pass at ``cutoff_hz``, over each whole sequence (Fig. 3)."""
    return ep.with_signals(np.stack([fft_lowpass(s, P.cutoff_hz, fs) for s in ep.signals]))


@dataclass
class Scaling:
    """Eq. 3 per channel: (x − mean) / (max − min), statistics of the whole data set."""

    mean: np.ndarray
    span: np.ndarray

    @classmethod
    def of(cls, signals: np.ndarray) -> "Scaling":
        flat = signals.reshape(-1, signals.shape[-1])
        return cls(flat.mean(axis=0), flat.max(axis=0) - flat.min(axis=0))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return (x - self.mean) / self.span


def windows(ep: Episodes, scaling: Scaling) -> Windows:
    win = ep.windows()
    win.X = scaling(win.X)
    return win


@dataclass
class Split:
    train: Windows
    val: Windows
    test: Windows


def split(win: Windows, P: Params) -> Split:
    """By experiment, in order: the first ``split[0]`` train, the next validate, the last test."""
    a, b, _ = P.split
    e = np.arange(P.n_experiments)
    return Split(win.in_groups(e[:a]), win.in_groups(e[a:a + b]), win.in_groups(e[a + b:]))


# -- models (section IV.B-C) ----------------------------------------------------------------------
def train_config(P: Params, epochs: int, desc: str, seed: int | None = None) -> TrainConfig:
    return TrainConfig(epochs=epochs, batch_size=P.batch_size, lr=P.lr, patience=P.patience,
                       seed=P.seed if seed is None else seed, progress=P.progress, desc=desc)


def training_seeds(P: Params) -> tuple[int, ...]:
    """The seeds of each compared model (``n_seeds`` of them, the first ``P.seed``)."""
    return tuple(P.seed + k for k in range(P.n_seeds))


def sweep_training_seeds(P: Params) -> tuple[int, ...]:
    """The seeds of each layer-sweep cell (``sweep_seeds`` of them, the first ``P.seed``)."""
    return tuple(P.seed + k for k in range(P.sweep_seeds))


def make_model(kind: str, layers: int, P: Params, epochs: int, seed: int | None = None, seeds=None):
    """The paper's MLP (flattened window, ReLU) or LSTM, MAE loss, with eq. 3 inputs (no re-scaling).

    ``seed`` (default ``P.seed``) fixes the initial weights and the shuffling; an MLP given
    ``seeds`` trains those seeds together (one seed-batched network, each seed as its own fit).
    ω (±250 deg/s) is z-scored for training and predictions mapped back (``scale_y``): the paper
    does not say how its label was scaled; an unscaled one leaves both nets far from it after
    tens of epochs at Adam's default rate."""
    seed = P.seed if seed is None else seed
    cfg = train_config(P, epochs, f"{kind} {layers} layers", seed)
    if kind == "MLP":
        return MLPRegressor(hidden=(P.hidden,) * layers, activation="relu", scale_X=False, scale_y=True, loss="mae",
                            config=cfg, seed=seed, seeds=None if seeds is None else tuple(seeds))
    if kind == "LSTM":
        if seeds is not None:
            raise ValueError("an LSTM trains one seed at a time")
        return LSTMRegressor(hidden=P.hidden, num_layers=layers, loss="mae", scale_X=False, scale_y=True, config=cfg,
                             seed=seed)
    raise ValueError(f"unknown model kind {kind!r}")


def inputs(kind: str, win: Windows) -> np.ndarray:
    return win.flat() if kind == "MLP" else win.X


PARTS = ("train", "val", "test")


def fit(kind: str, layers: int, s: Split, P: Params, epochs: int | None = None, seeds=None) -> dict:
    """Train one configuration for each of ``seeds`` (default ``(P.seed,)``): MLP seeds together in
    one seed-batched network, LSTM seeds one after another.

    Returns ``{"summary", "pred"}``: the summary holds per-seed lists (accuracy, eq. 9, on
    train/val/test; epochs run; best epoch; 1 where early stopping ended the training, 0 where the
    epoch cap did) and the job's wall time; ``pred[part]`` is (seeds, windows)."""
    import torch

    torch.set_num_threads(1)
    seeds = tuple(int(x) for x in (seeds if seeds is not None else (P.seed,)))
    epochs = epochs or P.epochs
    X = {part: inputs(kind, getattr(s, part)) for part in PARTS}
    t0 = time.perf_counter()
    if kind == "MLP":
        model = make_model(kind, layers, P, epochs, seeds=seeds)
        model.fit(X["train"], s.train.y, X["val"], s.val.y)
        hists = list(model.histories_)
        n_par = model.for_seed(seeds[0]).n_parameters
        pred = {part: model.predict_all(X[part]).reshape(len(seeds), -1) for part in PARTS}
    else:
        hists, per = [], []
        for seed in seeds:
            model = make_model(kind, layers, P, epochs, seed=seed)
            model.fit(X["train"], s.train.y, X["val"], s.val.y)
            hists.append(model.history_)
            per.append({part: np.asarray(model.predict(X[part]), float).ravel() for part in PARTS})
        n_par = model.n_parameters
        pred = {part: np.stack([p[part] for p in per]) for part in PARTS}
    wall = time.perf_counter() - t0
    out = {"kind": kind, "layers": layers, "n_parameters": n_par, "seeds": list(seeds),
           "epochs_run": [h.epochs_run for h in hists], "best_epoch": [h.best_epoch for h in hists],
           "stopped_early": [int(h.stopped_early) for h in hists],
           "train_s": [wall], "s_per_epoch": [wall / max(1, sum(h.epochs_run for h in hists) if kind == "LSTM"
                                                       else max(h.epochs_run for h in hists))]}
    for part in PARTS:
        out[f"{part}_acc"] = [metrics.accuracy(p, getattr(s, part).y) for p in pred[part]]
    return {"summary": out, "pred": pred}


def merge_fits(fits: list[dict]) -> dict:
    """One configuration's fits (e.g. an LSTM's seeds trained as separate jobs) as one: per-seed
    lists and wall times concatenated in order, predictions stacked."""
    first = fits[0]["summary"]
    out = {k: (sum((f["summary"][k] for f in fits), []) if isinstance(v, list) else v) for k, v in first.items()}
    pred = {part: np.concatenate([f["pred"][part] for f in fits]) for part in fits[0]["pred"]}
    return {"summary": out, "pred": pred}


@dataclass(frozen=True)
class Job:
    """One training job: ``role`` is "mlp", "lstm", "mlp_raw" (the compared models) or "sweep"."""

    role: str
    kind: str
    layers: int
    data: str          # "filtered" or "raw"
    seeds: tuple
    epochs: int


def jobs(P: Params) -> list[Job]:
    """Every training of the study, longest first so two workers finish together: the LSTM's seeds
    one job each, then the sweep's LSTM cells (deepest first, one job a seed), then the MLPs
    (seeds batched in one job)."""
    seeds, sweep = training_seeds(P), sweep_training_seeds(P)
    out = [Job("lstm", "LSTM", P.lstm_layers, "filtered", (k,), P.epochs) for k in seeds]
    out += [Job("sweep", "LSTM", n, "filtered", (k,), P.sweep_epochs) for n in sorted(P.sweep_lstm, reverse=True)
            for k in sweep]
    out += [Job("mlp", "MLP", P.mlp_layers, "filtered", seeds, P.epochs),
            Job("mlp_raw", "MLP", P.mlp_layers, "raw", seeds, P.epochs)]
    out += [Job("sweep", "MLP", n, "filtered", sweep, P.sweep_epochs) for n in sorted(P.sweep_mlp, reverse=True)]
    return out


def _run_job(job: Job, splits: dict, P: Params) -> dict:
    q = P if job.role != "sweep" else P.replace(progress=False)
    out = fit(job.kind, job.layers, splits[job.data], q, epochs=job.epochs, seeds=job.seeds)
    if job.role == "sweep":
        out["pred"] = {}  # the sweep's cells need only their accuracies
    return out


def train_all(splits: dict, P: Params) -> dict:
    """All trainings of :func:`jobs` in one ``studylib.parallel.map`` call: {"mlp", "lstm",
    "mlp_raw"} → {"summary", "pred"} (the compared models, on the filtered data but "mlp_raw"),
    and "sweep" → the Fig. 4 cells' summaries, MLP then LSTM, by layers."""
    todo = jobs(P)
    done = parallel.map(partial(_run_job, splits=splits, P=P), todo, desc="trainings")
    groups: dict = {}
    for job, out in zip(todo, done):
        groups.setdefault((job.role, job.kind, job.layers), []).append((job.seeds, out))
    merged = {key: merge_fits([o for _, o in sorted(v, key=lambda t: t[0])]) for key, v in groups.items()}
    res = {role: merged[(role, kind, layers)] for role, kind, layers in
           (("mlp", "MLP", P.mlp_layers), ("lstm", "LSTM", P.lstm_layers), ("mlp_raw", "MLP", P.mlp_layers))}
    grids = (("MLP", P.sweep_mlp), ("LSTM", P.sweep_lstm))
    res["sweep"] = [merged[("sweep", kind, n)]["summary"] for kind, grid in grids for n in sorted(grid)]
    return res


def epoch_costs(s: Split, P: Params, repeats: int = 3) -> dict:
    """Seconds one training epoch of the chosen MLP and of the LSTM takes, measured here, in this
    process, in turns (MLP, LSTM, MLP, ...), the minimum over ``repeats``: a one-epoch fit of each
    on the training set with its validation pass (the build and the label scaling add a little
    to both). The cost side of the speed claim; the epochs come from the trainings themselves."""
    import torch

    torch.set_num_threads(1)
    q = P.replace(progress=False)
    best = {"MLP": float("inf"), "LSTM": float("inf")}
    for _ in range(repeats):
        for kind, layers in (("MLP", P.mlp_layers), ("LSTM", P.lstm_layers)):
            model = make_model(kind, layers, q, epochs=1)
            t0 = time.perf_counter()
            model.fit(inputs(kind, s.train), s.train.y, inputs(kind, s.val), s.val.y)
            best[kind] = min(best[kind], time.perf_counter() - t0)
    return best


def multiply_adds(kind: str, layers: int, P: Params, n_channels: int = 6) -> int:
    """Multiply-adds of one forward pass of one window: the work per sample, counted."""
    h = P.hidden
    if kind == "MLP":
        sizes = [P.flap_samples * n_channels] + [h] * layers + [1]
        return sum(a * b for a, b in zip(sizes, sizes[1:]))
    per_step = sum(4 * h * ((n_channels if k == 0 else h) + h) for k in range(layers))
    return P.flap_samples * per_step + h


def band_share(signals: np.ndarray, cutoff_hz: float, fs: float = 120.0) -> np.ndarray:
    """Per channel, the share of the signals' power (each sequence's mean removed) above ``cutoff_hz``."""
    x = signals - signals.mean(axis=1, keepdims=True)
    spec = np.abs(np.fft.rfft(x, axis=1)) ** 2
    f = np.fft.rfftfreq(x.shape[1], 1 / fs)
    return spec[:, f > cutoff_hz].sum(axis=(0, 1)) / spec.sum(axis=(0, 1))
# -- positions (sections V.C-D, eqs. 2 and 10) -----------------------------------------------------
def integrate(omega: np.ndarray, T: float) -> np.ndarray:
    """Eq. 2 solved for the angles: θ_n = 90° + T Σ_{k≤n} ω_k, for each of the N nodes."""
    return REST + T * np.cumsum(np.atleast_2d(omega), axis=1)


def end_node_correction(theta_hat: np.ndarray) -> np.ndarray:
    """Eq. 10: θ'_n = θ_n + (n/N)·E_final with E_final = 90° − θ_N, then clipped to [60, 120]°."""
    theta_hat = np.atleast_2d(theta_hat)
    N = theta_hat.shape[1]
    e_final = REST - theta_hat[:, -1:]
    n = np.arange(1, N + 1)[None, :]
    return np.clip(theta_hat + n / N * e_final, *ANGLE_LIMITS)


def position_errors(theta_true, omega_pred, T: float) -> dict:
    """Mean and last-node |deviation| (deg) before and after eq. 10, per sequence (lists)."""
    before = integrate(omega_pred, T)
    after = end_node_correction(before)
    dev_b, dev_a = np.abs(before - theta_true), np.abs(after - theta_true)
    return {"mean_before": dev_b.mean(axis=1), "last_before": dev_b[:, -1], "mean_after": dev_a.mean(axis=1),
            "last_after": dev_a[:, -1], "theta_before": before, "theta_after": after}


POSITION_KEYS = ("mean_before", "last_before", "mean_after", "last_after")


def position_summary(theta_true: np.ndarray, omega_pred: np.ndarray, T: float) -> tuple[dict, dict]:
    """Sections V.C-D for every MLP seed: ``omega_pred`` is (seeds, sequences · flaps), the test
    windows in order. Returns ({"positions": the means over the test sequences, one per seed,
    "positions_first": the first seed's first sequence (Fig. 6)}, the first seed's
    :func:`position_errors` for the figure and the replay)."""
    theta_true = np.atleast_2d(theta_true)
    omega = np.asarray(omega_pred, float).reshape(-1, *theta_true.shape)
    per = [position_errors(theta_true, om, T) for om in omega]
    summary = {"positions": {k: [float(np.mean(p[k])) for p in per] for k in POSITION_KEYS},
               "positions_first": {k: float(per[0][k][0]) for k in POSITION_KEYS}}
    return summary, per[0]


# -- validation (section V.E, eqs. 11-12) ---------------------------------------------------------
def replay_commands(theta_after: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """The robot input from corrected angles: (θ', ω' by eq. 2)."""
    theta = np.atleast_2d(theta_after)
    return theta, angular_velocity(theta, T)


def _replays(job):
    plant_params, theta, omega, flap_samples, seed, pause_s = job
    run = FinPlant(FinParams(**plant_params)).dataset(theta, omega, flap_samples, seed=seed, pause_s=pause_s)
    return run.ft


def validation_runs(plant: FinPlant, P: Params, vg1_cmd, vg2_theta, vg1_true_theta) -> dict:
    """Group 1: the predicted commands replayed ``n_repeats`` times. Group 2: a new input run
    2·``n_repeats`` times (test1, test2 pairs). Beyond the paper, the Group 1 target's own true
    commands replayed ``n_repeats`` times ("vg1_floor": the random error of that very sequence).
    Raw F/T (repeats, samples, 6) each; the three runs go through ``studylib.parallel.map``."""
    T = flap_period(P, plant)
    th1, om1 = vg1_cmd
    th2 = np.atleast_2d(vg2_theta)
    jobs = [(asdict(plant.params), np.repeat(th1, P.n_repeats, 0), np.repeat(om1, P.n_repeats, 0),
             P.flap_samples, 10_000 + P.seed, P.pause_s),
            (asdict(plant.params), np.repeat(th2, 2 * P.n_repeats, 0),
             np.repeat(angular_velocity(th2, T), 2 * P.n_repeats, 0), P.flap_samples, 20_000 + P.seed, P.pause_s)]
    th3 = np.atleast_2d(vg1_true_theta)
    jobs.append((asdict(plant.params), np.repeat(th3, P.n_repeats, 0),
                 np.repeat(angular_velocity(th3, T), P.n_repeats, 0), P.flap_samples, 30_000 + P.seed, P.pause_s))
    ft1, ft2, ft3 = parallel.map(_replays, jobs, desc="validation runs")
    return {"vg1": ft1, "vg2_test1": ft2[0::2], "vg2_test2": ft2[1::2], "vg1_floor": ft3}


def dtw_error(target: np.ndarray, achieved: np.ndarray, method: str, radius: int) -> float:
    """Eq. 12 in %: DTW(target, achieved) / DTW(target, 0); the denominator is ‖target‖ exactly
    (against an all-zero sequence the diagonal path is optimal), so only the numerator is warped."""
    return 100.0 * metrics.dtw(target, achieved, method=method, radius=radius) / float(np.linalg.norm(target))


def dtw_errors(target: np.ndarray, achieved: np.ndarray, span: np.ndarray, radius: int) -> dict:
    """Per channel and overall (channels divided by their eq. 3 range, zero kept) eq. 12 errors,
    by fastdtw (radius ``radius``, squared Euclidean local cost, eq. 11's root) and exact DTW."""
    out = {}
    for method in ("fast", "exact"):
        per = [dtw_error(target[:, c], achieved[:, c], method, radius) for c in range(target.shape[1])]
        out[method] = {"channels": per, "overall": dtw_error(target / span, achieved / span, method, radius)}
    return out


def _pair_errors(pair, span, radius):
    target, achieved = pair
    return dtw_errors(target, achieved, span, radius)


GROUPS = ("vg1", "vg2", "vg1_floor")


def validation_errors(target: np.ndarray, filt: dict, span: np.ndarray, P: Params) -> dict:
    """Eq. 12 for every test of the three groups, the pairs through ``studylib.parallel.map``
    (fastdtw is pure Python): Group 1 and its floor against ``target``, Group 2's test2 against
    its test1. Returns :func:`summarise_groups` of them."""
    pairs = {"vg1": [(target, a) for a in filt["vg1"]],
             "vg2": list(zip(filt["vg2_test1"], filt["vg2_test2"])),
             "vg1_floor": [(target, a) for a in filt["vg1_floor"]]}
    flat = [p for g in GROUPS for p in pairs[g]]
    errs = parallel.map(partial(_pair_errors, span=span, radius=P.dtw_radius), flat, desc="DTW")
    out, i = {}, 0
    for g in GROUPS:
        out[g] = errs[i:i + len(pairs[g])]
        i += len(pairs[g])
    return summarise_groups(out["vg1"], out["vg2"], out["vg1_floor"])


def summarise_groups(g1: list[dict], g2: list[dict], floor: list[dict]) -> dict:
    """Per group, eq. 12 by exact DTW (eq. 11 is the minimum over all warping paths): every test's
    overall and per-channel error and their means; fastdtw's overall errors beside them, and how
    far fastdtw lies from exact over all pairs of Groups 1 and 2."""
    def arr(g, method, key):
        return np.array([e[method][key] for e in g])

    out = {}
    for name, g in (("vg1", g1), ("vg2", g2), ("vg1_floor", floor)):
        out[name] = {"overall": arr(g, "exact", "overall").tolist(),
                     "channels": arr(g, "exact", "channels").tolist(),
                     "channels_mean": arr(g, "exact", "channels").mean(axis=0).tolist(),
                     "overall_mean": float(arr(g, "exact", "overall").mean()),
                     "overall_fast": arr(g, "fast", "overall").tolist(),
                     "overall_mean_fast": float(arr(g, "fast", "overall").mean())}
    fast = np.concatenate([np.c_[arr(g, "fast", "channels"), arr(g, "fast", "overall")] for g in (g1, g2)])
    exact = np.concatenate([np.c_[arr(g, "exact", "channels"), arr(g, "exact", "overall")] for g in (g1, g2)])
    rel = (fast - exact) / exact
    out["fastdtw_vs_exact"] = {"median_rel": float(np.median(rel)), "max_rel": float(rel.max()),
                               "min_rel": float(rel.min()), "pairs": int(rel.size)}
    return out


# -- the scorecard ----------------------------------------------------------------------------
PAPER = {"mlp_acc": 0.968, "lstm_acc": 0.957, "filter_gain": 0.15, "mean_before": 6.54, "mean_after": 1.04,
         "last_before": 12.63, "saturation_layers": 5}
# The claims' tests, fixed in this module before any run, each from the paper's words (section quoted).
ACC_FLOOR = 0.95     # §V.A reports 96.8 % (MLP) and 95.7 % (LSTM): both networks above 95 %
TOL_PP = 0.01        # depth claims (§V.A-B, Fig. 4): a change under one accuracy point is "not significant";
#                      the paper reports its MLP-LSTM gap of 1.1 points as a difference worth stating
KNEE = 4             # §V.A "more than three" hidden layers are stable; §V.B "saturates after 5 layers",
#                      counting the output as the paper does for its 4-hidden-layer 174-100-100-100-100-1 net
FILTER_GAIN = 0.075  # §IV.A "improves model accuracy by about 15%": at least half of those 15 points
CUT_FACTOR = 3.0     # §V.D "significantly improved", 6.54° → 1.04° (6.3-fold) in Fig. 6: at least 3-fold
SHARE_MAX = 0.5      # §V.E "a relatively small proportion of the total error": less than half of it

CLAIMS = (
    claims_engine.Threshold(
        "mlp_accuracy", "The MLP's test accuracy (eq. 9) is above 95 %", paper_value=PAPER["mlp_acc"],
        op=">", threshold=ACC_FLOOR),
    claims_engine.Threshold(
        "lstm_accuracy", "The LSTM's test accuracy (eq. 9) is above 95 %", paper_value=PAPER["lstm_acc"],
        op=">", threshold=ACC_FLOOR),
    claims_engine.Order(
        "mlp_ahead_of_lstm", "The MLP is more accurate than the LSTM on the test set (eq. 9)",
        paper_value=[PAPER["mlp_acc"], PAPER["lstm_acc"]], names=("MLP", "LSTM"), descending=True),
    claims_engine.Order(
        "mlp_converges_faster", "The MLP converges faster than the LSTM: fewer epochs until early stopping "
        "(patience 30) ends its training", paper_value="faster convergence (§V.A)", names=("MLP", "LSTM")),
    claims_engine.Order(
        "mlp_trains_faster", "The MLP's training takes less time than the LSTM's: its epochs to the stopping "
        "rule times the cost of one epoch, measured in turns in one process",
        paper_value="shorter training time (§V.A, Fig. 4a)", names=("MLP", "LSTM")),
    claims_engine.Trend(
        "mlp_saturates", f"MLP validation accuracy rises (more than a point) up to {KNEE} hidden layers, then "
        "stays within a point of it (saturates)", paper_value="saturates after 5 layers (§V.B)",
        shape="levels_off", direction="increasing", knee=KNEE, tol=TOL_PP, relative=False),
    claims_engine.Every(
        "shallow_mlp_fits_poorly", f"MLPs of one and of two hidden layers fit poorly: each one's validation "
        f"accuracy is more than a point below the {KNEE}-layer MLP's", paper_value="1-2 layers fit poorly (§V.A)",
        op=">", threshold=TOL_PP, direction=0.0),
    claims_engine.Trend(
        "lstm_declines_with_depth", "LSTM validation accuracy falls with depth: more than a point lower at the "
        "deepest sweep point than at the shallowest", paper_value="decreases rapidly (§V.A)",
        shape="decreasing", tol=TOL_PP, relative=False),
    claims_engine.Order(
        "filter_improves_accuracy", "The 30 Hz low-pass improves the MLP's test accuracy by about 15 % "
        f"(by at least {100 * FILTER_GAIN:g} points)", paper_value=PAPER["filter_gain"],
        names=("filtered", "unfiltered"), descending=True, margin=FILTER_GAIN),
    claims_engine.Order(
        "eq10_cuts_deviation", f"Eq. 10 cuts the mean angle deviation at least {CUT_FACTOR:.0f}-fold",
        paper_value=[PAPER["mean_after"], PAPER["mean_before"]], names=("after", "before"),
        margin=CUT_FACTOR - 1, relative=True),
    claims_engine.Order(
        "vg1_above_vg2", "Validation Group 1's DTW error (eq. 12) is above Group 2's (Fig. 8)",
        paper_value="VG1 > VG2 (Fig. 8)", names=("VG1", "VG2"), descending=True),
    claims_engine.Band(
        "gap_small_against_random", "The command error, VG1 − VG2, is a small share (under half) of the total "
        "error VG1", paper_value="a relatively small proportion (§V.E)", lo=0.0, hi=SHARE_MAX),
    claims_engine.Every(
        "torques_fz_match_better", "In both validation groups each of F_z, T_x, T_y and T_z matches its target "
        "better than F_x and F_y do (eq. 12 per channel)", paper_value="Tx, Ty, Tz, Fz better (§V.E)",
        op="<", threshold=0.0),
    claims_engine.Order(
        "vg1_above_own_floor", "Beyond the paper: on Group 1's own sequence, the predicted input's DTW error is "
        "above that of the sequence's true input replayed (the command error resolved on one sequence)",
        beyond=True, names=("VG1", "true input"), descending=True),
)
_C = {c.id: c for c in CLAIMS}
STUDY = Study(
    name=NAME,
    title="DNN inverse model of a batoid-inspired soft fin, validated by replay and DTW",
    citation="DNN-based Predictive model for a Batoid-inspired Soft Robot; "
             "shared/seeds/02_batoid_soft_robot_dnn.txt",
    params=Params,
    profiles=PROFILES,
    claims=CLAIMS,
)


def _undecidable(claim, why: str, ours=None, note: str = ""):
    """The claim as untestable, with the reason our data cannot decide it."""
    return claim._untestable(why, ours, note)


def _unless_capped(verdict, capped: list, cap: int):
    """``verdict``, or untestable (keeping its numbers) when a training it rests on ran into its
    epoch cap: the paper's networks are trained until early stopping ends them (§V.B), and one
    stopped by the cap may still be improving. ``capped``: (what, how many trainings) pairs."""
    if not capped:
        return verdict
    many = sum(k for _, k in capped) > 1
    names = [w for w, _ in capped]
    names = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    trained = "they are not trained networks" if many else "it is not a trained network"
    why = (f"{names} ran into {'their' if many else 'its'} cap of {cap} epochs before early stopping ended "
           f"{'them' if many else 'it'}, so {trained} in the paper's sense")
    return _undecidable(verdict.claim, why, verdict.ours, verdict.note)


def _capped(**models) -> list:
    """(what, how many) for each model (fit summary) of which some seed's training hit the epoch cap."""
    out = []
    for name, m in models.items():
        seeds = [s for s, early in zip(m["seeds"], m["stopped_early"]) if not early]
        if seeds:
            out.append((f"the {name}'s training{'s' if len(seeds) > 1 else ''} (seed{'s' if len(seeds) > 1 else ''} "
                        f"{', '.join(map(str, seeds))})", len(seeds)))
    return out


def _pct(xs) -> str:
    return ", ".join(f"{100 * x:.2f}" for x in xs)


def _sweep_claims(res: dict) -> list:
    """Fig. 4's three claims on the layer sweep (validation accuracy, per seed)."""
    cap = res["sweep_epochs"]
    sw = {kind: {r["layers"]: r["val_acc"] for r in res["sweep"] if r["kind"] == kind} for kind in ("MLP", "LSTM")}
    capped = {}
    for kind in ("MLP", "LSTM"):
        layers = [r["layers"] for r in res["sweep"] if r["kind"] == kind and not all(r["stopped_early"])]
        n = sum(1 for r in res["sweep"] if r["kind"] == kind and r["layers"] in layers for e in r["stopped_early"]
                if not e)
        capped[kind] = [(f"the {kind} sweep training{'s' if n > 1 else ''} of {', '.join(map(str, layers))} hidden "
                         f"layer{'s' if layers[-1] > 1 or len(layers) > 1 else ''}", n)] if layers else []
    notes = {kind: f"{kind} validation accuracy by hidden layers (per seed): "
                   + "; ".join(f"{k}: {_pct(v)} %" for k, v in sw[kind].items()) + "." for kind in sw}
    m_sw, l_sw = sw["MLP"], sw["LSTM"]
    out = [_C["mlp_saturates"].evaluate(m_sw, note=notes["MLP"])]
    shallow = _C["shallow_mlp_fits_poorly"]
    gaps = {f"{k} layer{'s' if k > 1 else ''}": list(np.subtract(m_sw[KNEE], m_sw[k]))
            for k in (1, 2) if k in m_sw and KNEE in m_sw}
    if KNEE not in m_sw or not gaps:
        means = {str(k): round(float(np.mean(v)), 4) for k, v in m_sw.items()}
        out.append(_undecidable(shallow, f"the sweep lacks the {KNEE}-layer MLP or MLPs of one or two layers",
                                means, notes["MLP"]))
    else:
        out.append(shallow.evaluate(gaps, note=f"Values: the {KNEE}-layer MLP's validation accuracy minus each "
                                                f"shallow one's, paired by seed. {notes['MLP']}"))
    out.append(_C["lstm_declines_with_depth"].evaluate(l_sw, note=notes["LSTM"]))
    kinds = ("MLP", "MLP", "LSTM")
    return [_unless_capped(v, capped[k], cap) for v, k in zip(out, kinds)]


def claims(res: dict) -> list:
    """The declared claims evaluated on the notebook's numbers (per-seed lists for the trained
    models, per-test lists for the validation groups): one engine Verdict each. A claim resting
    on a training that ran into its epoch cap comes out untestable (see :func:`_unless_capped`)."""
    mlp, lstm, raw = res["mlp"], res["lstm"], res["mlp_raw"]
    cap = res["epochs"]
    n = len(mlp["seeds"])
    out = []
    for key, m in (("mlp", mlp), ("lstm", lstm)):
        v = _C[f"{key}_accuracy"].evaluate(
            m["test_acc"], note=f"Test accuracy per seed {_pct(m['test_acc'])} %, after "
                                f"{', '.join(map(str, m['epochs_run']))} epochs.")
        out.append(_unless_capped(v, _capped(**{key.upper(): m}), cap))
    out.append(_unless_capped(_C["mlp_ahead_of_lstm"].evaluate(
        {"MLP": mlp["test_acc"], "LSTM": lstm["test_acc"]},
        note=f"Test accuracy on one test set, {n} seeds each, paired by seed."), _capped(MLP=mlp, LSTM=lstm), cap))
    # speed: a capped LSTM's count is a lower bound, which only makes the claim harder; a capped MLP's is not
    lower = (f" The LSTM reached the cap of {cap} epochs in some seed: its count is a lower bound."
             if _capped(LSTM=lstm) else "")
    out.append(_unless_capped(_C["mlp_converges_faster"].evaluate(
        {"MLP": mlp["epochs_run"], "LSTM": lstm["epochs_run"]},
        note=f"Epochs run per seed, MLP {mlp['epochs_run']}, LSTM {lstm['epochs_run']}; best epochs "
             f"{[b + 1 for b in mlp['best_epoch']]} vs {[b + 1 for b in lstm['best_epoch']]}.{lower}"),
        _capped(MLP=mlp), cap))
    cost = res.get("epoch_cost_s") or {}
    c_m, c_l = cost.get("MLP"), cost.get("LSTM")
    work = res.get("multiply_adds", {})
    times = ({"MLP": None, "LSTM": None} if c_m is None or c_l is None else
             {"MLP": [e * c_m for e in mlp["epochs_run"]], "LSTM": [e * c_l for e in lstm["epochs_run"]]})
    out.append(_unless_capped(_C["mlp_trains_faster"].evaluate(
        times, note=("The per-epoch costs were not measured." if times["MLP"] is None else
                     f"Seconds, per seed: epochs run × one epoch's cost, {c_m:.3f} s (MLP) and {c_l:.3f} s (LSTM), "
                     "the minimum of 3 one-epoch fits each, taken in turns in the notebook's process. Counted work per "
                     f"window, one forward pass: {work.get('MLP', 0):,} vs {work.get('LSTM', 0):,} "
                     f"multiply-adds.{lower}")), _capped(MLP=mlp), cap))

    out += _sweep_claims(res)

    gain = np.subtract(mlp["test_acc"], raw["test_acc"])
    out.append(_unless_capped(_C["filter_improves_accuracy"].evaluate(
        {"filtered": mlp["test_acc"], "unfiltered": raw["test_acc"]},
        note=f"Test accuracy, paired by seed; gain per seed {_pct(gain)} points (the paper's 'about 15 %' read as "
             "points of accuracy; at 97 % a relative reading gives nearly the same)."
             + ("" if np.mean(gain) > 0 else
                f" Above {res['cutoff_hz']:g} Hz lie {100 * res['raw_band_share']:.1f} % of the recorded "
                f"F/T power but already {100 * res['clean_band_share']:.1f} % of the noise-free F/T's "
                "(means over channels): our sensor noise, fixed before any run, is weak next to the "
                "plant's own fast content, much weaker than the paper's Fig. 3 shows. The filter "
                "mostly reshapes the short inertial transients of the servo's speed reversals, which "
                "carry the change of ω: the brick-wall FFT cut rings (Gibbs) around them, visible in "
                "Fig. 3b, d. That this costs the accuracy is our reading, not tested separately.")),
        _capped(MLP=mlp, **{"unfiltered MLP": raw}), cap))

    pos, first = res["positions"], res["positions_first"]
    ratio = np.divide(pos["mean_before"], pos["mean_after"])
    out.append(_unless_capped(_C["eq10_cuts_deviation"].evaluate(
        {"after": pos["mean_after"], "before": pos["mean_before"]},
        note=f"Mean deviation (deg) over the test sequences, per MLP seed: before {_list(pos['mean_before'])}, "
             f"after {_list(pos['mean_after'])} (ratios {_list(ratio, 1)}); last node before "
             f"{_list(pos['last_before'])}. The paper's numbers are one sequence's (Fig. 6); our first test "
             f"sequence: {first['mean_before']:.2f} → {first['mean_after']:.2f}°, last node "
             f"{first['last_before']:.2f}°."
             + ("" if np.mean(ratio) >= CUT_FACTOR else
                " Our ω errors are not a pure drift: eq. 10 removes the end error, but the "
                "deviations of the middle nodes (a random walk) partly remain.")), _capped(MLP=mlp), cap))

    # Group 1 replays the first MLP seed's commands: its claims rest on that training
    first_mlp = {k: (v[:1] if isinstance(v, list) else v) for k, v in mlp.items()}
    capped_vg = _capped(MLP=first_mlp)  # the replayed seed
    v = res["validation"]
    q = {g: claims_engine.quantity(v[g]["overall"]) for g in GROUPS}  # groups unpaired: their own tests
    tests = (f"Intervals over the {len(v['vg1']['overall'])} tests of each group (each in a new tank state; "
             "Group 1 replays the first MLP seed's commands, as the paper replays its one model's), not over seeds.")
    g1, g2, g0 = (v[g]["overall_mean"] for g in GROUPS)
    out.append(_unless_capped(_C["vg1_above_vg2"].evaluate(
        {"VG1": q["vg1"], "VG2": q["vg2"]},
        note=f"Mean eq. 12 error over all channels scaled by their eq. 3 range, exact DTW: {g1:.2f} vs {g2:.2f} % "
             f"(fastdtw {v['vg1']['overall_mean_fast']:.2f} vs {v['vg2']['overall_mean_fast']:.2f}). {tests} The "
             "groups use different sequences, as in the paper, so their random errors differ too."), capped_vg, cap))
    d = claims_engine.difference(q["vg1"], q["vg2"], relative=True)  # VG2 / VG1 − 1
    share = claims_engine.Quantity(-d.mean, -d.hi, -d.lo, d.n)       # (VG1 − VG2) / VG1
    out.append(_unless_capped(_C["gap_small_against_random"].evaluate(
        share, note=f"Values: (VG1 − VG2) / VG1 with {g1:.2f} and {g2:.2f} %; interval from the two groups' "
                    f"intervals{'' if share.finite else ' (unbounded: the interval of VG1 reaches zero)'}. {tests}"
                    + (" Negative: Group 1 lies below Group 2, so the gap does not measure a command error; it "
                       "is the difference between two sequences' random errors." if share.mean < 0 else "")),
        capped_vg, cap))
    items, means = {}, []
    for g, label in (("vg1", "VG1"), ("vg2", "VG2")):
        ch = np.asarray(v[g]["channels"])
        worst_f = np.minimum(ch[:, 0], ch[:, 1])  # better than F_x and F_y: below the smaller of the two
        for j in (2, 3, 4, 5):
            items[f"{label} {CHANNELS[j]}"] = list(ch[:, j] - worst_f)
        means.append(f"{label} " + ", ".join(f"{c} {e:.1f}" for c, e in zip(CHANNELS, v[g]["channels_mean"])))
    out.append(_unless_capped(_C["torques_fz_match_better"].evaluate(
        items, note="Values: each channel's eq. 12 error minus the smaller of F_x's and F_y's in the same test "
                    f"(percentage points; below 0 is better). Means per channel (%): {'; '.join(means)}. {tests}"),
        capped_vg, cap))
    out.append(_unless_capped(_C["vg1_above_own_floor"].evaluate(
        {"VG1": q["vg1"], "true input": q["vg1_floor"]},
        note=f"Group 1's target replayed with the predicted and with its true commands: {g1:.2f} vs {g0:.2f} %. "
             f"{tests}"), capped_vg, cap))
    return out


def _list(xs, digits: int = 2) -> str:
    return "[" + ", ".join(f"{x:.{digits}f}" for x in xs) + "]"
# -- notebook plumbing: set-up, tables and figures ---------------------------------------------
WALL_CLOCK = ("train_s", "s_per_epoch", "epoch_cost_s")  # wall-clock keys: timings, not metrics


def numbers(obj):
    """``obj`` without its strings and wall-clock figures (results.json's metrics hold only
    numbers a rerun reproduces); the sweep's list becomes a dict keyed ``<kind>_<layers>``."""
    if isinstance(obj, dict):
        return {k: numbers(v) for k, v in obj.items() if not isinstance(v, str) and k not in WALL_CLOCK}
    if isinstance(obj, list) and obj and isinstance(obj[0], dict) and "kind" in obj[0]:
        return {f"{r['kind']}_{r['layers']}": numbers(r) for r in obj}
    return obj


def wall_clock(res: dict) -> dict:
    """The wall-clock figures of ``res``, for timings: each training job's ``train_s`` and
    ``s_per_epoch`` (lists, one a job), and the measured one-epoch costs ``epoch_cost_s``."""
    fits = {k: v for k, v in res.items() if isinstance(v, dict) and "train_s" in v}
    fits.update({f"sweep_{r['kind']}_{r['layers']}": r for r in res.get("sweep", [])})
    out = {name: {k: fit[k] for k in ("train_s", "s_per_epoch")} for name, fit in fits.items()}
    if "epoch_cost_s" in res:
        out["epoch_cost_s"] = dict(res["epoch_cost_s"])
    return out


def describe_plant(plant: FinPlant) -> str:
    from ..results import markdown_table

    p = plant.params
    rows = [("fin span × chord", f"{p.span * 100:.0f} cm × {(p.spar_chord + p.n_plates * p.plate_chord) * 100:.1f} cm"),
            ("plates (chordwise) × mass", f"{p.n_plates} × {p.plate_mass * 1e3:.1f} g, spar {p.spar_mass * 1e3:.0f} g"),
            ("hinge spring / damper", f"{p.stiffness:g} N·m/rad (×{p.stiffness_taper} a hinge), {p.damping:g} N·m·s/rad"),
            ("water", f"ρ = {p.rho:g} kg/m³, C_d = {p.cd}, C_f = {p.cf}, {p.n_strips} strips a link"),
            ("inflow disturbance", f"±{p.inflow_amp} m/s × {p.inflow_modes} modes ≤ {p.inflow_fmax} Hz (x and z)"),
            ("sensor", f"{p.fs:g} Hz; noise {p.noise_force} N / {p.noise_torque} N·m + tone {p.vib_band[0]:g}-{p.vib_band[1]:g} Hz"),
            ("physics step", f"{p.dt * 1e3:.3f} ms ({p.substeps} steps a sample)")]
    return markdown_table(("part", "value"), rows)


def accuracy_rows(res: dict):
    """Means over the seeds (test accuracy with its range); the training cost is counted: epochs
    run times the measured cost of one epoch (``res["epoch_cost_s"]``, MLP and LSTM)."""
    header = ("model", "hidden layers", "parameters", "seeds", "train acc", "val acc", "test acc (min-max)",
              "paper test acc", "epochs run", "training cost (s)")
    cost = res.get("epoch_cost_s") or {}
    rows = []
    for key, label, paper in (("mlp", "MLP", PAPER["mlp_acc"]), ("lstm", "LSTM", PAPER["lstm_acc"]),
                              ("mlp_raw", "MLP, unfiltered data", "-")):
        m = res[key]
        c = cost.get(m["kind"])
        rows.append((label, m["layers"], m["n_parameters"], len(m["seeds"]), float(np.mean(m["train_acc"])),
                     float(np.mean(m["val_acc"])),
                     f"{np.mean(m['test_acc']):.4f} ({min(m['test_acc']):.4f}-{max(m['test_acc']):.4f})", paper,
                     float(np.mean(m["epochs_run"])), "-" if c is None else float(c * np.mean(m["epochs_run"]))))
    return header, rows


def dtw_rows(val: dict):
    header = ("group",) + tuple(f"{c} (%)" for c in CHANNELS) + ("overall (%)", "overall, fastdtw (%)")
    rows = [(label,) + tuple(val[k]["channels_mean"]) + (val[k]["overall_mean"], val[k]["overall_mean_fast"])
            for k, label in (("vg1", "Validation Group 1 (predicted input)"), ("vg2", "Validation Group 2 (same input twice)"),
                             ("vg1_floor", "Group 1's sequence, true input (beyond the paper)"))]
    return header, rows


def plot_fig3(raw: np.ndarray, filt: np.ndarray, fs: float = 120.0, seconds: float = 3.0):
    """Fig. 3: forces (a, b) and torques (c, d), unfiltered and filtered, over the first seconds."""
    import matplotlib.pyplot as plt

    n = min(int(seconds * fs), len(raw))
    t = np.arange(n) / fs
    fig, axes = plt.subplots(2, 2, figsize=(11, 5.5), sharex=True)
    for col, (data, label) in enumerate(((raw, "unfiltered"), (filt, f"low-pass 30 Hz"))):
        for c in range(3):
            axes[0, col].plot(t, data[:n, c], lw=0.8, label=CHANNELS[c])
            axes[1, col].plot(t, data[:n, 3 + c] * 1e3, lw=0.8, label=CHANNELS[3 + c])
        axes[0, col].set_title(f"({'ab'[col]}) forces, {label}")
        axes[1, col].set_title(f"({'cd'[col]}) torques, {label}")
        axes[0, col].set_ylabel("force (N)")
        axes[1, col].set_ylabel("torque (mN·m)")
        axes[1, col].set_xlabel("time (s)")
    for ax in axes.ravel():
        ax.legend(frameon=False, fontsize=8, ncol=3)
    fig.suptitle("Fig. 3: mount F/T of one sequence, raw and FFT low-passed at 30 Hz")
    fig.tight_layout()
    return fig
def plot_fig4(sweep: list[dict]):
    """Fig. 4; with several seeds a cell shows their mean (time: the cell's wall time a seed)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for kind, colour in (("MLP", "C0"), ("LSTM", "C3")):
        rows = [r for r in sweep if r["kind"] == kind]
        L = [r["layers"] for r in rows]
        axes[0].plot(L, [np.sum(r["train_s"]) / len(r["seeds"]) for r in rows], "o-", color=colour, label=kind)
        axes[1].plot(L, [100 * np.mean(r["train_acc"]) for r in rows], "o-", color=colour, label=f"{kind} training")
        axes[1].plot(L, [100 * np.mean(r["val_acc"]) for r in rows], "s--", color=colour, label=f"{kind} validation")
    axes[0].set_ylabel("training time (s)")
    axes[1].set_ylabel("accuracy, eq. 9 (%)")
    axes[0].set_title("(a) training time (wall clock, on a shared worker)")
    axes[1].set_title("(b) training and validation accuracy")
    for ax in axes:
        ax.set_xlabel("hidden layers")
        ax.legend(frameon=False, fontsize=8)
    fig.suptitle("Fig. 4: MLP and LSTM against the number of hidden layers")
    fig.tight_layout()
    return fig


def plot_fig5(s: Split, pred: dict, n: int = 123):
    """Fig. 5 for the first seed (``pred[part]`` is (seeds, windows))."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    for ax, part, title in ((axes[0], "train", "(a) training set"), (axes[1], "test", "(b) test set")):
        y = getattr(s, part).y[:n]
        ax.plot(y, "k.-", lw=0.8, label="true ω")
        ax.plot(np.atleast_2d(pred[part])[0, :n], "C1x", label="MLP prediction (first seed)")
        ax.set_title(title)
        ax.set_xlabel("flap (window) index")
        ax.legend(frameon=False, fontsize=8)
    axes[0].set_ylabel("angular velocity ω (deg/s)")
    fig.suptitle("Fig. 5: predicted and true angular velocity (first three sequences of each set)")
    fig.tight_layout()
    return fig


def plot_fig6(theta_true, before, after):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 3.6))
    n = np.arange(1, len(theta_true) + 1)
    ax.plot(n, theta_true, "k.-", label="true θ")
    ax.plot(n, before, "C3x--", label="predicted (eq. 2 integration)")
    ax.plot(n, after, "C2o:", ms=4, label="adjusted (eq. 10)")
    ax.set_xlabel("node n (flap)")
    ax.set_ylabel("servo angle θ (deg)")
    ax.legend(frameon=False, fontsize=8)
    ax.set_title("Fig. 6: true, predicted and adjusted angular positions of one test sequence")
    fig.tight_layout()
    return fig


def plot_fig7(target, achieved, fs: float = 120.0):
    import matplotlib.pyplot as plt

    t = np.arange(len(target)) / fs
    fig, axes = plt.subplots(3, 2, figsize=(11, 7), sharex=True)
    for c, ax in enumerate(axes.T.ravel()):
        scale = 1.0 if c < 3 else 1e3
        ax.plot(t, target[:, c] * scale, "k", lw=0.9, label="target")
        ax.plot(t, achieved[:, c] * scale, "C1", lw=0.9, alpha=0.85, label="validation (predicted input)")
        ax.set_title(f"({'abcdef'[c]}) {CHANNELS[c]}")
        ax.set_ylabel("N" if c < 3 else "mN·m")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(frameon=False, fontsize=8)
    fig.suptitle("Fig. 7: Validation Group 1, target and achieved F/T (filtered)")
    fig.tight_layout()
    return fig


def plot_fig8(val: dict):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    for ax, key, title in ((axes[0], "vg1", "Validation Group 1 (overall error)"),
                           (axes[1], "vg2", "Validation Group 2 (random error)")):
        e = val[key]["overall"]
        bars = ax.bar(np.arange(1, len(e) + 1), e, color="C0" if key == "vg1" else "C2")
        ax.bar_label(bars, fmt="%.1f", fontsize=7)
        ax.axhline(np.mean(e), color="k", ls="--", lw=0.8, label=f"mean {np.mean(e):.1f} %")
        ax.set_title(title)
        ax.set_xlabel("test")
        ax.legend(frameon=False, fontsize=8)
    axes[0].set_ylabel("DTW error, eq. 12 (%)")
    fig.suptitle("Fig. 8: DTW percentage error of each test (all six channels, eq. 3-scaled)")
    fig.tight_layout()
    return fig
