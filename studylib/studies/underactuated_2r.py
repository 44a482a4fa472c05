"""Study 03: real-time prediction of the passive joint of an under-actuated 2R arm by an ANN.

Paper: Al-Assadi, Mat Isa, Hasan, Rahman and Heimann, "Development of a real-time-position
prediction algorithm for under-actuated robot manipulator by using of artificial neural network"
(``shared/seeds/03_underactuated_passive_joint_ann.txt``). A horizontal 2R arm with friction has
only joint 1 driven (DC motor, 100:1 gearbox); a square-wave command (Fig. 3) moves it and the
passive joint follows by dynamic coupling (Fig. 6). A 3-25-1 sigmoid network, inputs (active
angle, torque, time) and output the passive angle, each channel scaled, is trained by the
generalised delta rule (eqs. 5-14, learning rate 0.9, per-pattern updates) on 75 sets for
100,000 iterations (Fig. 7); it predicts the passive angle with a 4.9 % average absolute error
(Fig. 8).

Everything the notebook computes lives here, so it is tested: the runs, the 75 sets, the
scaling, the delta rule itself (vectorised across seeds: one pattern per seed per iteration),
the beyond-the-paper checks (an unseen excitation, a network on recent history instead of time,
eqs. 2-3 simulated as a physics predictor), the metrics the notebook records (``collect_metrics``),
the scorecard (its claims are declared once, ``CLAIMS``, and scored by ``studylib.claims``) and the
figures, each plot function named after the file the notebook saves (``plot_fig7`` → ``fig7.png``).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field, replace

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter

from .. import claims as claims_engine
from .. import plots
from ..cache import Cache
from ..dataset import Dataset
from ..params import ParameterError, StudyParams, bounded
from ..plants.arm2r import Arm2RModel, Arm2RParams, Arm2RPlant, link_inertials, square_command
from ..progress import tqdm
from ..results import markdown_table
from ..seeds import child_stream
from . import Study

NAME = "03_underactuated_2r"
PAPER_ERROR_PCT = 4.9          # the paper's average absolute error after 100,000 iterations


@dataclass(frozen=True)
class Params(StudyParams):
    duration: float = bounded(1.0, 600.0)          # s, length of each recorded run
    amplitude: float = bounded(0.0, 5.0, lo_open=True)   # V, training square wave (Fig. 3)
    period: float = bounded(0.1, 60.0)             # s, training square wave
    test_amplitude: float = bounded(0.0, 5.0, lo_open=True)  # V, the unseen excitation
    test_period: float = bounded(0.1, 60.0)        # s, the unseen excitation
    n_sets: int = bounded(10, 100_000)             # input-output sets (paper: 75)
    hidden: int = bounded(1, 10_000)               # hidden sigmoid units (paper: 25)
    lr: float = bounded(0.0, 10.0, lo_open=True)   # learning factor eta (paper: 0.9)
    iterations: int = bounded(1, 100_000_000)      # per-pattern updates (paper: 100,000)
    long_iterations: int = bounded(1, 1_000_000_000)  # the same network trained on, to this many
    record_every: int = bounded(1, 100_000_000)    # iterations between points of Fig. 7
    n_seeds: int = bounded(1, 1000)                # networks trained side by side (seeds)
    scale: tuple[float, ...] = bounded(0.0, 1.0, length=2)  # every channel min-max scaled to this
    init_range: float = bounded(0.0, 10.0, lo_open=True)    # initial weights uniform in ±init_range
    history_lags: int = bounded(1, 100)            # history network: samples of q1 and tau it sees
    history_step: float = bounded(0.0, 60.0, lo_open=True)  # s between those samples
    model_error: float = bounded(-0.9, 10.0)       # physics predictor: friction off by this fraction

    def check(self):
        if not self.scale[0] < self.scale[1]:
            raise ParameterError(f"parameter 'scale' must be (low, high) with low < high, got {self.scale}")
        if self.long_iterations < self.iterations:
            raise ParameterError(f"parameter 'long_iterations' ({self.long_iterations}) must be at least "
                                 f"'iterations' ({self.iterations})")
        if self.record_every > self.iterations:
            raise ParameterError(f"parameter 'record_every' ({self.record_every}) must not exceed "
                                 f"'iterations' ({self.iterations})")
        # counts against what the recorded runs give (the arm's default parameters, as the notebook's
        # plant), before anything is simulated: the arithmetic of command(), the plant's logging and
        # history_features()
        arm = Arm2RParams()
        n, dt = run_samples(self, arm), log_interval(arm)
        if self.n_sets > n:
            raise ParameterError(f"parameter 'n_sets' ({self.n_sets}) exceeds the {n} samples a run of "
                                 f"'duration' = {self.duration:g} s logs (every {arm.sample_every} steps of "
                                 f"{arm.dt:g} s); use n_sets <= {n} or a longer duration")
        shift = history_shift(self.history_step, dt)
        if self.history_lags > 1 and shift < 1:
            raise ParameterError(f"parameter 'history_step' ({self.history_step:g} s) rounds to no sample at "
                                 f"the {dt:g} s between logged samples: the history network's "
                                 f"{self.history_lags} instants would all be the same one")
        window = shift * (self.history_lags - 1)
        if self.history_step * (self.history_lags - 1) >= self.duration or window >= n:
            raise ParameterError(f"parameter 'history_step' ({self.history_step:g} s) with 'history_lags' "
                                 f"({self.history_lags}): the history window (history_step · (history_lags − 1), "
                                 f"{window} logged samples) must be shorter than 'duration' ({self.duration:g} s, "
                                 f"{n} samples)")


PROFILES = {
    "ci": dict(duration=8.0, iterations=6000, long_iterations=12000, record_every=300, n_seeds=2,
               progress=False),
    "paper": dict(n_seeds=20, long_iterations=7_500_000),
}

# -- data -----------------------------------------------------------------------------------------
def n_steps(P: StudyParams, arm: Arm2RParams) -> int:
    """Simulation steps of one run: ``duration`` in steps of the arm's ``dt``."""
    return int(round(P.duration / arm.dt))


def run_samples(P: StudyParams, arm: Arm2RParams) -> int:
    """Samples one run logs: the plant keeps every ``sample_every``-th of its ``n_steps`` (the first
    included)."""
    return len(range(0, n_steps(P, arm), arm.sample_every))


def log_interval(arm: Arm2RParams) -> float:
    """s between logged samples."""
    return arm.sample_every * arm.dt


def command(P: Params, plant: Arm2RPlant, test: bool = False) -> np.ndarray:
    """The square-wave command (V), one value a simulation step, of the training or unseen run."""
    t = np.arange(n_steps(P, plant.params)) * plant.params.dt
    return (square_command(t, P.test_amplitude, P.test_period) if test
            else square_command(t, P.amplitude, P.period))


def make_run(P: Params, plant: Arm2RPlant | None = None, test: bool = False) -> Dataset:
    """Record one square-wave run of the arm (cached under ``data/``)."""
    plant = plant or Arm2RPlant()
    amp, per = (P.test_amplitude, P.test_period) if test else (P.amplitude, P.period)
    key = {"plant": asdict(plant.params), "duration": P.duration, "amplitude": amp, "period": per}
    cache = Cache(P.data_dir or None)
    return cache.dataset(f"{NAME}/arm2r", key,
                         lambda: plant.dataset(command(P, plant, test), progress=P.progress,
                                               desc="unseen run" if test else "training run"),
                         code=(Arm2RPlant, square_command))  # the key follows their source files


def set_indices(n_samples: int, n_sets: int) -> np.ndarray:
    """The paper's sets: ``n_sets`` samples evenly spread over the run (first and last included)."""
    if n_sets > n_samples:
        raise ParameterError(f"n_sets ({n_sets}) exceeds the run's {n_samples} logged samples")
    return np.unique(np.round(np.linspace(0, n_samples - 1, n_sets)).astype(int))


def time_features(ds: Dataset) -> np.ndarray:
    """The paper's inputs per sample: (active angle rad, torque N·m, time s)."""
    return np.column_stack([ds.q[:, 0], ds.tau[:, 0], ds.t])


def history_shift(step: float, dt: float) -> int:
    """Logged samples between the history network's instants: ``step`` s rounded to samples of ``dt`` s."""
    return int(round(step / dt))


def history_features(ds: Dataset, lags: int, step: float) -> np.ndarray:
    """Inputs without time: q1 and tau now and at ``lags − 1`` earlier instants ``step`` s apart
    (before t = 0 the arm was at rest at its start: the first sample is repeated)."""
    shift = history_shift(step, float(ds.t[1] - ds.t[0]))
    cols = []
    for ch in (ds.q[:, 0], ds.tau[:, 0]):
        for j in range(lags):
            k = j * shift
            cols.append(np.concatenate([np.full(k, ch[0]), ch[:len(ch) - k]]) if k else ch)
    return np.column_stack(cols)


@dataclass(frozen=True)
class MinMax:
    """Per-channel linear scaling of [min, max] onto [low, high] (the paper scaled each channel)."""

    lo: np.ndarray
    hi: np.ndarray
    low: float = 0.1
    high: float = 0.9

    @classmethod
    def fit(cls, X, low: float = 0.1, high: float = 0.9) -> "MinMax":
        X = np.asarray(X, dtype=float).reshape(len(X), -1)
        return cls(X.min(axis=0), X.max(axis=0), float(low), float(high))

    def _span(self):
        return np.where(self.hi > self.lo, self.hi - self.lo, 1.0)

    def transform(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float).reshape(len(X), -1)
        return self.low + (self.high - self.low) * (X - self.lo) / self._span()

    def inverse(self, Z) -> np.ndarray:
        return self.lo + (np.asarray(Z, dtype=float) - self.low) * self._span() / (self.high - self.low)


# -- the generalised delta rule (eqs. 5-14) -------------------------------------------------------
def sigmoid(x):
    """Eq. 7."""
    return 1.0 / (1.0 + np.exp(-x))


@dataclass
class Net:
    """S networks of one hidden sigmoid layer and one sigmoid output, trained side by side.

    W_ij: (S, n_in + 1, H) input → hidden; W_jk: (S, H + 1) hidden → output. The last row of
    each is the weight from an always-on unit (output 1), i.e. the units' thresholds: eqs. 5-14
    are written without them; as usual they are learnt as one more input with the same rule.
    """

    W_ij: np.ndarray
    W_jk: np.ndarray

    @classmethod
    def init(cls, n_in: int, hidden: int, n_seeds: int, init_range: float, seed: int) -> "Net":
        rng = np.random.default_rng(seed)
        return cls(rng.uniform(-init_range, init_range, (n_seeds, n_in + 1, hidden)),
                   rng.uniform(-init_range, init_range, (n_seeds, hidden + 1)))

    def forward(self, X):
        """Hidden outputs O_j (S, N, H) and outputs O_k (S, N) for inputs X (N, n_in) or (S, N, n_in)."""
        X = np.asarray(X, dtype=float)
        if X.ndim == 2:
            X = np.broadcast_to(X, (self.W_ij.shape[0],) + X.shape)
        Xb = np.concatenate([X, np.ones(X.shape[:-1] + (1,))], axis=-1)
        O_j = sigmoid(Xb @ self.W_ij)                                   # eqs. 5-7
        O_k = sigmoid(O_j @ self.W_jk[:, :-1, None] + self.W_jk[:, -1:, None])[..., 0]
        return O_j, O_k

    def predict(self, X) -> np.ndarray:
        """Outputs (S, N) in scaled units."""
        return self.forward(X)[1]


def delta_rule_step(net: Net, x: np.ndarray, d: np.ndarray, lr: float) -> np.ndarray:
    """One per-pattern update of every network in place (eqs. 5-14); returns the errors e_k (S,).

    x: (S, n_in) one input pattern per network, d: (S,) its desired output. Forward pass (eqs.
    5-7); output delta δ_k = O_k(1 − O_k)(d − O_k) (eq. 11); hidden deltas
    δ_j = O_j(1 − O_j) δ_k W_jk (eq. 12, with the weights before this update); then
    W_ij += η δ_j O_i (eq. 13) and W_jk += η δ_k O_j (eq. 14, eq. 10's ΔW).
    """
    W_ij, W_jk = net.W_ij, net.W_jk
    S = W_ij.shape[0]
    O_i = np.empty((S, x.shape[1] + 1))
    O_i[:, :-1] = x
    O_i[:, -1] = 1.0
    O_j = np.empty((S, W_jk.shape[1]))
    O_j[:, :-1] = 1.0 / (1.0 + np.exp(-np.einsum("si,sij->sj", O_i, W_ij)))
    O_j[:, -1] = 1.0
    O_k = 1.0 / (1.0 + np.exp(-np.einsum("sj,sj->s", O_j, W_jk)))
    e_k = d - O_k                                                       # eq. 8
    delta_k = O_k * (1.0 - O_k) * e_k                                   # eq. 11
    h = O_j[:, :-1]
    delta_j = h * (1.0 - h) * (delta_k[:, None] * W_jk[:, :-1])         # eq. 12
    W_jk += lr * delta_k[:, None] * O_j                                 # eq. 14
    W_ij += lr * O_i[:, :, None] * delta_j[:, None, :]                  # eq. 13
    return e_k


def error_E(net: Net, X, d) -> np.ndarray:
    """Eq. 9 summed over the patterns, per network (S,)."""
    return 0.5 * ((np.asarray(d)[None, :] - net.predict(X)) ** 2).sum(axis=1)


def abs_error_pct(y, yhat, span: float) -> np.ndarray:
    """Average absolute error in percent of ``span`` (the passive angle's range): (…,)."""
    return 100.0 * np.mean(np.abs(np.asarray(yhat) - np.asarray(y)), axis=-1) / span


@dataclass
class Fit:
    """A trained set of networks with its scalers and learning curve (Fig. 7)."""

    net: Net
    x_scale: MinMax
    y_scale: MinMax
    curve_iter: np.ndarray      # (R,) iteration counts
    curve_pct: np.ndarray       # (R, S) average absolute error (% of the passive range) on the sets
    wall_s: float
    checkpoints: dict = field(default_factory=dict)   # {iteration: Net} copies taken on the way

    def at(self, iteration: int) -> "Fit":
        """This fit with the weights it had after ``iteration`` updates (a checkpoint)."""
        return replace(self, net=self.checkpoints[iteration])

    def curve_until(self, iteration: int) -> tuple[np.ndarray, np.ndarray]:
        keep = self.curve_iter <= iteration
        return self.curve_iter[keep], self.curve_pct[keep]

    @property
    def span(self) -> float:
        return float(self.y_scale.hi[0] - self.y_scale.lo[0])

    @property
    def iterations_per_s(self) -> float:
        """Delta-rule iterations (of all seeds at once) per wall second of the training."""
        return int(self.curve_iter[-1]) / self.wall_s

    def predict(self, X) -> np.ndarray:
        """Passive angle (S, N) rad for raw inputs X (N, n_in)."""
        return self.y_scale.inverse(self.net.predict(self.x_scale.transform(X)))


def train(X, y, P: Params, desc: str = "delta rule", iterations: int | None = None,
          checkpoints=()) -> Fit:
    """Scale each channel, then run the delta rule for ``iterations`` (default ``P.iterations``)
    per-pattern updates on ``n_seeds`` networks at once; each network sweeps the sets in its own
    shuffled order. Copies of the weights are kept after each iteration count in ``checkpoints``.

    The initial weights come from ``default_rng(P.seed)`` (``Net.init``), the orders from the seed's
    stream named "presentation order" (``studylib.seeds.child_stream``); both networks of the study
    (time and history inputs) are trained from the same seed, hence the same orders."""
    xs = MinMax.fit(X, *P.scale)
    ys = MinMax.fit(np.asarray(y).reshape(-1, 1), *P.scale)
    Xs, ds = xs.transform(X), ys.transform(np.asarray(y).reshape(-1, 1))[:, 0]
    n, S = len(Xs), P.n_seeds
    net = Net.init(Xs.shape[1], P.hidden, S, P.init_range, P.seed)
    rng = child_stream(P.seed, "presentation order")
    span = P.scale[1] - P.scale[0]
    curve_it, curve = [0], [abs_error_pct(ds, net.predict(Xs), span)]
    order = np.empty((S, 0), dtype=int)
    rows = np.arange(S)
    t0 = time.perf_counter()
    n_iter = int(iterations or P.iterations)
    keep = set(int(c) for c in checkpoints)
    saved = {}
    for it in tqdm(range(1, n_iter + 1), desc=desc, disable=not P.progress, mininterval=1.0,
                   miniters=P.record_every):
        k = (it - 1) % n
        if k == 0:
            order = rng.permuted(np.tile(np.arange(n), (S, 1)), axis=1)
        idx = order[rows, k]
        delta_rule_step(net, Xs[idx], ds[idx], P.lr)
        if it % P.record_every == 0 or it == n_iter:
            curve_it.append(it)
            curve.append(abs_error_pct(ds, net.predict(Xs), span))
        if it in keep:
            saved[it] = Net(net.W_ij.copy(), net.W_jk.copy())
    return Fit(net, xs, ys, np.array(curve_it), np.array(curve), time.perf_counter() - t0, saved)


# -- the physics predictor (eqs. 2-3 simulated) ---------------------------------------------------
def physics_predict(ds: Dataset, plant: Arm2RPlant, model: Arm2RModel, u: np.ndarray) -> np.ndarray:
    """The passive angle (N,) rad at the logged samples, by integrating eqs. 2-3 of ``model``
    from the run's initial state under the known command ``u`` (one value a step)."""
    P = plant.params
    Q, _ = model.simulate(plant.motor_torque(u), ds.extras["q_true"][0], ds.qd[0], P.dt)
    return Q[:-1][::P.sample_every][: len(ds), 1]


# -- the whole experiment -------------------------------------------------------------------------
def passive_span(ds: Dataset) -> float:
    return float(ds.q[:, 1].max() - ds.q[:, 1].min())


def physics_metrics(P: Params, plant: Arm2RPlant, ds: Dataset, ds_test: Dataset) -> tuple[dict, dict]:
    """Eqs. 2-3 as a predictor on the training run ``ds`` and the unseen one ``ds_test`` (each under
    its own command), with the plant's exact parameters and with F, b off by ``model_error``:
    (errors % {"exact"|"mis": {"train_pct", "unseen_pct"}}, predictions rad {(model, run): (N,)})."""
    runs = {"train": (ds, command(P, plant)), "unseen": (ds_test, command(P, plant, test=True))}
    models = {"exact": plant.model, "mis": plant.model.scaled(friction=1.0 + P.model_error)}
    errors, preds = {}, {}
    for label, model in models.items():
        for run, (ds, u) in runs.items():
            q2 = physics_predict(ds, plant, model, u)
            preds[(label, run)] = q2
            errors.setdefault(label, {})[f"{run}_pct"] = float(abs_error_pct(ds.q[:, 1], q2, passive_span(ds)))
    return errors, preds


def evaluate(fit: Fit, X_sets, y_sets, X_all, y_all, span_all: float) -> dict:
    """Errors (mean, std and per seed) on the sets and on every logged sample of a run."""
    e_sets = abs_error_pct(y_sets, fit.predict(X_sets), fit.span)
    e_all = abs_error_pct(y_all, fit.predict(X_all), span_all)
    return {"sets_pct": float(e_sets.mean()), "sets_pct_std": float(e_sets.std()),
            "all_pct": float(e_all.mean()), "all_pct_std": float(e_all.std()),
            "sets_pct_seeds": e_sets.tolist(), "all_pct_seeds": e_all.tolist()}


def sweep_iterations(P: Params) -> int:
    """The other reading of the paper's "100,000 iterations": that many sweeps of the sets."""
    return P.iterations * P.n_sets


def paper_checkpoints(P: Params) -> list[int]:
    """Iteration counts at which the paper's network keeps a copy of its weights: the paper's count
    read as presentations and, when the long run gets that far, read as sweeps of the sets."""
    return [P.iterations] + ([sweep_iterations(P)] if sweep_iterations(P) <= P.long_iterations else [])


def train_paper_net(P: Params, ds: Dataset, sets) -> Fit:
    """The paper's network (inputs q1, τ, t) trained on the sets of ``ds`` on to ``long_iterations``,
    keeping the weights at ``paper_checkpoints`` (``fit.at(P.iterations)``: after the paper's count)."""
    return train(time_features(ds)[sets], ds.q[sets, 1], P, desc="paper's network", iterations=P.long_iterations,
                 checkpoints=paper_checkpoints(P))


def train_history_net(P: Params, ds: Dataset, sets) -> Fit:
    """The history network (q1 and τ at ``history_lags`` instants) trained on the same sets, for the
    paper's count of iterations."""
    return train(history_features(ds, P.history_lags, P.history_step)[sets], ds.q[sets, 1], P,
                 desc="history network")


def _net_errors(fit: Fit, X, y, sets, X_test, y_test, span: float, span_test: float) -> dict:
    return {"train": evaluate(fit, X[sets], y[sets], X, y, span),
            "unseen": evaluate(fit, X[sets], y[sets], X_test, y_test, span_test)}


def paper_net_metrics(P: Params, fit_long: Fit, ds: Dataset, ds_test: Dataset, sets) -> dict:
    """The time-input network's errors: after the paper's count (``train``, ``unseen``), at the end
    of the long run (``long``, ``long_unseen``) and, when trained that far, after the paper's count
    read as sweeps of the sets (``sweeps``), each on the sets and on every sample of each run."""
    X, y, X_test, y_test = time_features(ds), ds.q[:, 1], time_features(ds_test), ds_test.q[:, 1]
    spans = (passive_span(ds), passive_span(ds_test))
    out = _net_errors(fit_long.at(P.iterations), X, y, sets, X_test, y_test, *spans)
    long = _net_errors(fit_long, X, y, sets, X_test, y_test, *spans)
    out["long"], out["long_unseen"] = long["train"], long["unseen"]
    if sweep_iterations(P) in fit_long.checkpoints:
        out["sweeps"] = evaluate(fit_long.at(sweep_iterations(P)), X[sets], y[sets], X, y, spans[0])
    return out


def history_net_metrics(P: Params, hfit: Fit, ds: Dataset, ds_test: Dataset, sets) -> dict:
    """The history network's errors on the training run and on the unseen one."""
    H, H_test = (history_features(d, P.history_lags, P.history_step) for d in (ds, ds_test))
    return _net_errors(hfit, H, ds.q[:, 1], sets, H_test, ds_test.q[:, 1], passive_span(ds),
                       passive_span(ds_test))


def learning_points(P: Params, fit_long: Fit, paper_net: dict) -> dict:
    """Fig. 7's curve at the points the convergence claim reads, per seed: before training, after
    the paper's count and at the end of the long run; x in multiples of the paper's count."""
    end = int(fit_long.curve_iter[-1])
    return {"x": [0.0, 1.0, end / P.iterations], "iterations": [0, P.iterations, end],
            "sets_pct_seeds": [np.asarray(fit_long.curve_pct[0]).tolist(),
                               paper_net["train"]["sets_pct_seeds"], paper_net["long"]["sets_pct_seeds"]]}


def collect_metrics(P: Params, ds: Dataset, ds_test: Dataset, sets, fit_long: Fit, hfit: Fit,
                    physics: dict, paper_net: dict | None = None, history_net: dict | None = None) -> dict:
    """Every number the scorecard and Table S1 read, as results.json stores it."""
    paper_net = paper_net or paper_net_metrics(P, fit_long, ds, ds_test, sets)
    history_net = history_net or history_net_metrics(P, hfit, ds, ds_test, sets)
    return {"passive_stuck_fraction": {"train": stick_fraction(ds), "unseen": stick_fraction(ds_test)},
            "paper_net": paper_net, "history_net": history_net, "physics": physics,
            "learning": learning_points(P, fit_long, paper_net),
            "n_seeds": P.n_seeds, "iterations": P.iterations, "long_iterations": int(fit_long.curve_iter[-1]),
            "sweep_iterations": sweep_iterations(P), "model_error": P.model_error,
            "history_lags": P.history_lags, "n_sets": len(sets)}


def stick_fraction(ds: Dataset, tol: float = 1e-6) -> float:
    """Share of logged samples at which the passive joint is stuck (|qd2| < tol rad/s)."""
    return float(np.mean(np.abs(ds.qd[:, 1]) < tol))


def run_summary(ds: Dataset, sets) -> str:
    """One line on the training run: its samples and sets, the joints' ranges, how often q2 sticks."""
    lo, hi = np.degrees(ds.q.min(axis=0)), np.degrees(ds.q.max(axis=0))
    return (f"{len(ds)} samples a run, {len(sets)} sets; q1 {lo[0]:.0f}° … {hi[0]:.0f}°, q2 {lo[1]:.0f}° … "
            f"{hi[1]:.0f}°; passive joint stuck in {stick_fraction(ds):.0%} of the samples")


# -- the scorecard --------------------------------------------------------------------------------
# Every test below is fixed here, before any run; the verdict levels are defined in studylib/claims.py.
# §5: "The average absolute error was 4.9 per cent after 100 000 iterations". The paper reports one
# network and no spread, and leaves the run length, the signal's size and the initial weights open:
# "near 4.9 %" is read as at most twice it (declared with the study, unchanged since).
WITHIN_FACTOR = 2.0
ERROR_LIMIT = WITHIN_FACTOR * PAPER_ERROR_PCT
# §4 trains "until for each input vector the output vector ... is the same as (or sufficiently close
# to) the desired output vector", and §5 stops and reports at 100,000 iterations (Fig. 7): so by then
# training on should buy little. The paper gives no number; "little" is under 10 % (relative), the
# tolerance the study declared for it from the start. The curve is read at 0, at the paper's count
# and at the end of the long run (x in multiples of the paper's count: the knee is x = 1).
LEVEL_TOL = 0.10

CLAIMS = claims_engine.declare(
    claims_engine.Threshold(
        "avg_abs_error",
        "§5: after the paper's 100,000 iterations (read as single pattern presentations) the 3-25-1 "
        f"network's average absolute error on its 75 training sets is near the paper's 4.9 % (at most "
        f"{ERROR_LIMIT:.1f} %, twice it; in % of the passive range)",
        paper_value=PAPER_ERROR_PCT, op="<=", threshold=ERROR_LIMIT),
    claims_engine.Threshold(
        "avg_abs_error_sweeps",
        "§5 with the other reading of 'iteration': after 100,000 sweeps of the 75 sets (7,500,000 "
        f"presentations) the average absolute error on the sets is at most {ERROR_LIMIT:.1f} % (twice the "
        "paper's 4.9 %)",
        paper_value=PAPER_ERROR_PCT, op="<=", threshold=ERROR_LIMIT),
    claims_engine.Trend(
        "converges",
        "Fig. 7 with §4's stopping rule: the error curve has levelled off by the 100,000 iterations at "
        f"which the paper stops: it falls by more than {LEVEL_TOL:.0%} up to them, and training on changes "
        f"it by less than {LEVEL_TOL:.0%} (x: iterations in multiples of the paper's count)",
        paper_value=100000, shape="levels_off", knee=1.0, direction="decreasing", tol=LEVEL_TOL, relative=True),
    claims_engine.Threshold(
        "generalises_unseen",
        "Beyond the paper (which tests only on its training trajectory): model-free, the same network "
        f"predicts the passive angle of an unseen square-wave excitation too (error at most {ERROR_LIMIT:.1f} % "
        "of that run's passive range, on every logged sample)",
        beyond=True, op="<=", threshold=ERROR_LIMIT),
    claims_engine.Threshold(
        "history_generalises",
        "Beyond the paper: a network that sees recent history of q1 and τ instead of time predicts the "
        f"unseen excitation's passive angle with an error of at most {ERROR_LIMIT:.1f} %",
        beyond=True, op="<=", threshold=ERROR_LIMIT),
    claims_engine.Order(
        "history_beats_time_input",
        "Beyond the paper: on the unseen excitation the history network's error is below the time-input "
        "network's (same seeds, every logged sample)",
        beyond=True, names=("history network", "time-input network")),
    claims_engine.Order(
        "friction_uncertainty_hurts_models",
        "Beyond the paper, section 1's argument: on the training run, eqs. 2-3 with their friction "
        "coefficients off by model_error (20 % by default) predict the passive angle worse than the "
        "network trained on that run (both on every logged sample of it)",
        beyond=True, names=("network", "eqs. 2-3, friction off")),
)

STUDY = Study(
    name=NAME,
    title="ANN prediction of the passive joint of an under-actuated 2R arm with friction",
    citation="Al-Assadi et al., Development of a real-time-position prediction algorithm for "
             "under-actuated robot manipulator by using of artificial neural network; "
             "shared/seeds/03_underactuated_passive_joint_ann.txt",
    params=Params,
    profiles=PROFILES,
    claims=CLAIMS,
)


def _on_unseen(claim_id: str, net: dict, note: str) -> claims_engine.Verdict:
    """The claim ``claim_id`` scored on a network's per-seed errors over every logged sample of the
    unseen run (``net``: the metrics of :func:`paper_net_metrics` or :func:`history_net_metrics`)."""
    return CLAIMS[claim_id].evaluate(net["unseen"]["all_pct_seeds"], note=note)


def claims(m: dict) -> list[claims_engine.Verdict]:
    """The scorecard (engine verdicts) from the metrics of :func:`collect_metrics`."""
    paper, hist, phys, learn = m["paper_net"], m["history_net"], m["physics"], m["learning"]
    n = m["n_seeds"]
    out = []

    tr = paper["train"]
    out.append(CLAIMS["avg_abs_error"].evaluate(
        tr["sets_pct_seeds"],
        note=(f"Mean over {n} seeds of the error on the {m['n_sets']} sets; on every logged sample of the "
              f"same run, between the sets, {tr['all_pct']:.2f} %. Plain per-pattern descent at η = 0.9 "
              "creeps (Fig. S1); the paper's run length, signal and initial weights are not given.")))

    sw = paper.get("sweeps")
    out.append(CLAIMS["avg_abs_error_sweeps"].evaluate(
        None if sw is None else sw["sets_pct_seeds"],
        note=(f"This profile trains to {m['long_iterations']:,} presentations, short of the "
              f"{m['sweep_iterations']:,} this reading needs." if sw is None else
              f"Mean over {n} seeds after {m['sweep_iterations']:,} presentations; on every logged sample "
              f"{sw['all_pct']:.2f} %.")))

    pts = {float(x): v for x, v in zip(learn["x"], learn["sets_pct_seeds"])}
    path = " → ".join(f"{np.mean(v):.2f} % at {it:,}" for it, v in zip(learn["iterations"], learn["sets_pct_seeds"]))
    out.append(CLAIMS["converges"].evaluate(
        pts, note=(f"Mean error on the sets {path} iterations ({n} seeds; relative changes paired by seed; "
                   "the interval shown is that of the fall up to the paper's count).")))

    un, hu = paper["unseen"], hist["unseen"]
    out.append(_on_unseen(
        "generalises_unseen", paper,
        f"After {m['long_iterations']:,} iterations: {paper['long_unseen']['all_pct']:.2f} %. Time is one "
        "of its inputs, so the network learns this one trajectory q2(t) rather than the arm; the "
        "passive angle depends on the whole past of the motion (stick-slip), which (q1, τ, t) at one "
        "instant cannot tell apart."))
    out.append(_on_unseen(
        "history_generalises", hist,
        f"On its training sets the history net reaches {hist['train']['sets_pct']:.2f} %. A finite window "
        "cannot recover an angle that integrates every earlier slip (in a stick phase q2 is wherever the "
        "last slide left it)."))

    out.append(CLAIMS["history_beats_time_input"].evaluate(
        {"history network": hu["all_pct_seeds"], "time-input network": un["all_pct_seeds"]},
        note=f"Errors in % of the unseen run's passive range, {n} seeds each, paired by seed."))

    out.append(CLAIMS["friction_uncertainty_hurts_models"].evaluate(
        {"network": tr["all_pct_seeds"], "eqs. 2-3, friction off": phys["mis"]["train_pct"]},
        note=(f"Friction off by {m['model_error']:+.0%}; errors in % of the training run's passive range, "
              f"network over {n} seeds. On the unseen run the mis-identified model gives "
              f"{phys['mis']['unseen_pct']:.2f} % against the network's {un['all_pct']:.2f} %; with exact "
              f"parameters eqs. 2-3 give {phys['exact']['unseen_pct']:.2g} % there (the plant is that model).")))
    return out


# -- notebook plumbing ----------------------------------------------------------------------------
def describe_plant(plant: Arm2RPlant) -> str:
    """A Markdown table of the arm's parameters for the notebook."""
    P, M = plant.params, plant.model
    (m1, r1, i1), (m2, r2, i2) = link_inertials(P)
    rows = [
        ("link lengths l1, l2", f"{P.l1:.2f} m, {P.l2:.2f} m", "section 3"),
        ("link section", f"{1e3 * P.section:.0f} × {1e3 * P.section:.0f} × {1e3 * P.wall:.0f} mm aluminium tube", "ours"),
        ("masses m1 (with elbow hub), m2", f"{m1:.3f} kg, {m2:.3f} kg", "ours"),
        ("c1, c2, c3 of section 2", f"{M.c1:.4f}, {M.c2:.4f}, {M.c3:.4f} kg·m²", "eqs. 2-3"),
        ("gearbox ratio, efficiency", f"{P.gear_ratio:.0f}:1, {P.efficiency:.0%}", "section 3 / ours"),
        ("motor law tau = eta·N·k_t·k_amp·u", f"{P.torque_per_volt:.2f} N·m/V", "linear, as section 3"),
        ("rotor inertia reflected J·N²", f"{P.reflected_inertia:.3f} kg·m² (in c1)", "ours"),
        ("Coulomb F1, F2", f"{P.F[0]:.3g}, {P.F[1]:.3g} N·m", "eqs. 2-3"),
        ("viscous b1, b2", f"{P.b[0]:.3g}, {P.b[1]:.3g} N·m·s/rad", "eqs. 2-3"),
        ("encoders", f"{P.counts[0]} counts/rev ({360 / P.counts[0]:.3f}°)", "ours"),
        ("step, logging rate", f"{1e3 * P.dt:.0f} ms, {1 / (P.dt * P.sample_every):.0f} Hz", "ours"),
    ]
    return markdown_table(("quantity", "value", "source"), rows)


def plot_fig3(ds: Dataset, ds_test: Dataset):
    """Fig. 3: the square-wave commands (V) and the joint torques they give."""
    fig, ax = plt.subplots(figsize=(9, 2.8))
    ax.plot(ds.t, ds.extras["u"], label="training run")
    ax.plot(ds_test.t, ds_test.extras["u"], "--", lw=1, label="unseen run (beyond the paper)")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("command u (V)")
    sec = ax.secondary_yaxis("right", functions=(lambda u: u * ds.tau[1, 0] / ds.extras["u"][1],
                                                 lambda t: t * ds.extras["u"][1] / ds.tau[1, 0]))
    sec.set_ylabel("joint-1 torque τ (N·m)")
    ax.legend(frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.32), ncol=2, fontsize=8)
    ax.set_title("Fig. 3: square-wave excitation of the active joint")
    fig.tight_layout()
    return fig


def plot_fig4(P: Params):
    """Fig. 4: the network, 3 inputs (q1, τ, t), ``hidden`` sigmoid units, the passive angle out."""
    fig, ax = plt.subplots(figsize=(4.6, 3.2))
    plots.network_diagram([("inputs q1, τ, t", 3), ("hidden sigmoid", P.hidden), ("passive q2", 1)],
                          title=f"Fig. 4: the 3-{P.hidden}-1 network", ax=ax)
    return fig


def plot_fig6(ds: Dataset, sets: np.ndarray):
    """Fig. 6: the active and passive angles of the training run, with the 75 sets marked."""
    fig, ax = plt.subplots(figsize=(9, 3.2))
    for j, label in ((0, "active joint q1"), (1, "passive joint q2")):
        ax.plot(ds.t, np.degrees(ds.q[:, j]), color=f"C{j}", label=label)
        ax.plot(ds.t[sets], np.degrees(ds.q[sets, j]), "o", ms=3, color=f"C{j}")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("joint angle (deg)")
    ax.legend(frameon=False, fontsize=8, title="dots: the training sets", title_fontsize=8)
    ax.set_title("Fig. 6: joint trajectories measured by the encoders")
    fig.tight_layout()
    return fig


def plot_fig7(P: Params, fit_long: Fit):
    """Fig. 7: the paper's network's learning curve up to the paper's count of iterations."""
    return _plot_learning({"paper's network (q1, τ, t)": fit_long}, until=P.iterations)


def plot_fig_s1(P: Params, fit_long: Fit, hfit: Fit):
    """Fig. S1: the learning curves of the paper's network (trained on past the paper's count,
    which is marked) and of the history network, on log axes."""
    return _plot_learning({"paper's network (q1, τ, t)": fit_long, "history network (past q1, τ)": hfit},
                          title="Fig. S1: learning curves, trained on past the paper's count", log_x=True,
                          mark=P.iterations)


def _plot_learning(fits: dict, until: int | None = None, title: str = "Fig. 7: building knowledge of the system",
                   log_x: bool = False, mark: int | None = None):
    """Average absolute error on the training sets against iterations (mean ± std over seeds) of
    each fit, up to ``until`` iterations; ``mark`` draws a vertical line at that iteration."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for k, (label, fit) in enumerate(fits.items()):
        it, pct = fit.curve_until(until) if until else (fit.curve_iter, fit.curve_pct)
        if log_x:
            it, pct = it[1:], pct[1:]
        mean, sd = pct.mean(axis=1), pct.std(axis=1)
        ax.plot(it, mean, color=f"C{k}", label=label)
        ax.fill_between(it, mean - sd, mean + sd, color=f"C{k}", alpha=0.2)
    ax.axhline(PAPER_ERROR_PCT, color="k", ls=":", lw=1, label="paper's final 4.9 %")
    if mark:
        ax.axvline(mark, color="0.4", ls="--", lw=1, label=f"{mark:,} iterations (the paper's)")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain)
    ax.tick_params(axis="y", which="minor", labelsize=7)
    if log_x:
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:,.0f}"))
        ax.xaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    ax.set_xlabel("iteration (one pattern presented, eqs. 13-14 applied once)")
    ax.set_ylabel("average absolute error (% of range)")
    ax.legend(frameon=False, fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_fig8(ds: Dataset, sets, fit: Fit):
    """Fig. 8: the passive angle of the training run, measured and as the network ``fit`` (after the
    paper's count) predicts it from (q1, τ, t), the sets marked."""
    return _plot_prediction(ds, sets, fit.predict(time_features(ds)),
                            "Fig. 8: predicted and measured passive angle (training run)")


def plot_fig_s2(P: Params, ds_test: Dataset, fit: Fit, hfit: Fit, phys_pred: dict):
    """Fig. S2: the unseen run's passive angle, measured and predicted by the paper's network
    ``fit``, against the history network (first seed) and eqs. 2-3 (``physics_metrics``'
    predictions, exact and with the friction off)."""
    extra = {"eqs. 2-3, exact": phys_pred[("exact", "unseen")],
             f"eqs. 2-3, friction {P.model_error:+.0%}": phys_pred[("mis", "unseen")],
             "history network (first seed)":
                 hfit.predict(history_features(ds_test, P.history_lags, P.history_step))[0]}
    return _plot_prediction(ds_test, None, fit.predict(time_features(ds_test)),
                            "Fig. S2: the unseen excitation: network (q1, τ, t) vs history net and eqs. 2-3", extra)


def _plot_prediction(ds: Dataset, sets, pred_all: np.ndarray, title: str, extra: dict | None = None):
    """Measured passive angle against the prediction over the run (seed 0, ± band of seeds); the
    sets marked when given, and the curves of ``extra`` ({label: (N,) rad}) dashed."""
    fig, ax = plt.subplots(figsize=(9, 3.4))
    ax.plot(ds.t, np.degrees(ds.q[:, 1]), "k", lw=1.5, label="measured q2 (encoder)")
    ax.plot(ds.t, np.degrees(pred_all[0]), color="C3", lw=1, label="network (first seed)")
    if len(pred_all) > 1:
        ax.fill_between(ds.t, np.degrees(pred_all.min(0)), np.degrees(pred_all.max(0)), color="C3",
                        alpha=0.2, label="range over seeds")
    if sets is not None:
        ax.plot(ds.t[sets], np.degrees(pred_all[0][sets]), "o", ms=3, color="C3", label="at the training sets")
    for k, (label, y) in enumerate((extra or {}).items()):
        ax.plot(ds.t, np.degrees(y), ls="--", lw=1, color=f"C{k + 4}", label=label)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("passive angle q2 (deg)")
    ax.legend(frameon=False, fontsize=8, ncol=2)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def summary_rows(m: dict):
    """Table S1: every predictor on the training and the unseen run (% of each run's passive range)."""
    header = ("predictor", "inputs", "training sets (%)", "whole training run (%)", "unseen run (%)")
    p, h, ph = m["paper_net"], m["history_net"], m["physics"]
    rows = [("paper's network 3-25-1", "q1, τ, t", p["train"]["sets_pct"], p["train"]["all_pct"],
             p["unseen"]["all_pct"]),
            (f"same, trained on to {m['long_iterations']:,} iterations", "q1, τ, t", p["long"]["sets_pct"],
             p["long"]["all_pct"], p["long_unseen"]["all_pct"]),
            ("history network", f"q1, τ at {m['history_lags']} instants", h["train"]["sets_pct"],
             h["train"]["all_pct"], h["unseen"]["all_pct"]),
            ("eqs. 2-3, exact parameters", "τ(t), initial state", "", ph["exact"]["train_pct"],
             ph["exact"]["unseen_pct"]),
            (f"eqs. 2-3, friction {m['model_error']:+.0%}", "τ(t), initial state", "",
             ph["mis"]["train_pct"], ph["mis"]["unseen_pct"])]
    return header, rows
