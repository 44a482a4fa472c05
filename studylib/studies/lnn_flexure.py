"""Study 01: a Lagrangian network plus a residual FNN as feedforward for a 2-DOF flexure manipulator.

Paper: "Feedforward Control for a Manipulator with Flexure Joints Using a Lagrangian Neural
Network" (``shared/seeds/01_lnn_feedforward_flexure_manipulator.txt``). A five-bar mechanism with
flexure joints is driven along smooth random end-effector paths (eq. 5) by a PD loop; from the
encoders and actuator forces a white-box parameter-linear model (eq. 2), a Lagrangian network
(DeLaN, eq. 3) and an FNN on the LNN's residue are identified, compared offline on test
trajectories and used as feedforward in closed loop.

Everything the notebook computes lives here, so it is tested: the trajectories and their
processing (differentiation, trimming, subsampling), the 17-column white-box regression with its
offsets, the LNN and FNN trainings and their side studies, Table 1, the offline test, the closed
loop, the extrapolation test and the scorecard's claims.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .. import claims as claims_engine
from .. import parallel
from ..cache import Cache
from ..dataset import Dataset
from ..params import ParameterError, StudyParams, bounded, one_of
from . import Study

NAME = "01_lnn_flexure"

# Section 3.1: the nine training sets (λ in s) and their offset groups (sets 8-9 differ).
TRAIN_WAVELENGTHS = (10.0, 8.0, 6.0, 4.0, 0.9, 0.8, 0.6, 0.5, 0.4)
TRAIN_GROUPS = (0, 0, 0, 0, 0, 0, 0, 1, 1)
# Section 3.5: ten test trajectories; the paper names λ = 7.0 and 0.5 and says they are generated
# like the training sets, so the others spread over the same two regimes (chosen before any run).
TEST_WAVELENGTHS = (9.0, 7.0, 5.0, 3.0, 2.0, 1.0, 0.85, 0.7, 0.5, 0.45)
TEST_GROUP = 0
FIG5_WAVELENGTHS = (7.0, 0.5)
TRACK_WAVELENGTH = 4.0          # section 3.6, Fig. 7
LNN_ACTIVATIONS = ("softplus", "sigmoid", "relu", "tanh")    # section 3.3, on 6 × 32
# Section 3.4 names no FNN candidates, only that "a similar procedure" to section 3.3's is followed:
# the four activations section 3.3 names (the grid held leaky ReLU in place of sigmoid until the
# claims audit; no activation outside the paper's list is a candidate of its choice).
FNN_ACTIVATIONS = ("softplus", "sigmoid", "relu", "tanh")    # section 3.4, on 3 × 16
N_WHITE_BOX = 13                # 5 mass/inertia, 6 stiffness, 2 damping (section 2.2)
N_OFFSET = 4                    # 2 × 2 offsets: (F_x, F_y) for sets 1-7 and for sets 8-9
PIPELINE = 1                    # version of process(): part of the cache key of the processed sets


@dataclass(frozen=True)
class Params(StudyParams):
    # -- data (section 3.1); durations in s
    train_duration: float = bounded(0, 10_000, lo_open=True)  # L of the nine training paths (paper: 120)
    train_trim: float = bounded(0, 5_000)                     # s dropped at each end (paper: 20 = 200,000 samples)
    test_duration: float = bounded(0, 10_000, lo_open=True)   # L of the ten test paths (paper: 40)
    test_trim: float = bounded(0, 5_000)                      # s dropped at each end (paper: 10)
    amplitude: float = bounded(0, 0.2, lo_open=True)          # m, peak |x|, |y| of the paths (paper: 0.03)
    cutoff_hz: float = bounded(0, 5_000, lo_open=True)        # low-pass before differentiating q
    store_every: int = bounded(1, 100_000)                    # keep every n-th processed sample
    # -- white box (section 3.2)
    wb_samples: int = bounded(20, 10_000_000)                 # samples identified on (paper: every 1000th = 7,200)
    # -- LNN (section 3.3)
    lnn_samples: int = bounded(10, 10_000_000)                # paper: 20,000 (every 400th)
    val_fraction: float = bounded(0, 1, lo_open=True, hi_open=True)  # validation part (paper: 0.3)
    lnn_layers: int = bounded(1, 64)                          # hidden layers (paper: 8)
    lnn_neurons: int = bounded(1, 4096)                       # neurons per layer (paper: 32)
    lnn_activation: str = one_of(*LNN_ACTIVATIONS)            # paper: tanh
    lnn_seeds: int = bounded(1, 100)                          # random initialisations (paper: 10)
    lnn_epochs: tuple[int, ...] = bounded(0, 100_000)         # epochs at each rate of lnn_lrs (paper: 40, 10, 10)
    lnn_lrs: tuple[float, ...] = bounded(0, 1, lo_open=True)  # Adam rates (paper: 1e-3, 1e-4, 1e-5)
    batch_size: int = bounded(1, 100_000)                     # paper: 32 (LNN and FNN)
    # side studies of section 3.3 (activation, size, samples): their own seeds and epochs
    study_seeds: int = bounded(1, 100)
    study_epochs: tuple[int, ...] = bounded(0, 100_000)       # one entry per rate of lnn_lrs
    size_layers: tuple[int, ...] = bounded(1, 64)             # hidden layers of the size grid
    size_neurons: tuple[int, ...] = bounded(1, 4096)          # neurons per layer of the size grid
    sample_counts: tuple[int, ...] = bounded(10, 10_000_000)  # samples (before the split) of the sample study
    act_layers: int = bounded(1, 64)                          # network of the activation study (paper: 6)
    act_neurons: int = bounded(1, 4096)                       # (paper: 32)
    # -- residual FNN (section 3.4)
    fnn_samples: int = bounded(10, 10_000_000)                # paper: 200,000
    fnn_layers: int = bounded(1, 64)                          # paper: 2
    fnn_neurons: int = bounded(1, 4096)                       # paper: 8
    fnn_seeds: int = bounded(1, 100)                          # paper: 3
    fnn_epochs: tuple[int, ...] = bounded(0, 100_000)         # epochs at each rate of fnn_lrs (paper: 100, 50)
    fnn_lrs: tuple[float, ...] = bounded(0, 1, lo_open=True)  # paper: 1e-3, 1e-4
    fnn_study_samples: int = bounded(10, 10_000_000)          # samples of the activation/size studies (paper: 50,000)
    fnn_study_epochs: tuple[int, ...] = bounded(0, 100_000)   # one entry per rate of fnn_lrs
    fnn_study_seeds: int = bounded(1, 100)
    fnn_act_layers: int = bounded(1, 64)                      # network of the FNN activation study (paper: 3)
    fnn_act_neurons: int = bounded(1, 4096)                   # (paper: 16)
    fnn_size_layers: tuple[int, ...] = bounded(1, 64)
    fnn_size_neurons: tuple[int, ...] = bounded(1, 4096)
    fnn_sample_counts: tuple[int, ...] = bounded(10, 10_000_000)  # Fig. 4 (paper: up to 200,000)
    # -- closed loop (section 3.6) and extrapolation (the paper's motivation, tested here)
    track_duration: float = bounded(0, 10_000, lo_open=True)  # s of the λ = 4.0 reference
    track_trim: float = bounded(0, 5_000)                     # s left out of the error at each end
    extrap_radius: float = bounded(0, 1, lo_open=True, hi_open=True)  # inner region: |xy| < r·amplitude

    def check(self):
        if len(self.lnn_epochs) != len(self.lnn_lrs) or len(self.study_epochs) != len(self.lnn_lrs):
            raise ParameterError(f"parameters 'lnn_epochs' {self.lnn_epochs} and 'study_epochs' "
                                 f"{self.study_epochs} need one entry per rate of 'lnn_lrs' {self.lnn_lrs}")
        if len(self.fnn_epochs) != len(self.fnn_lrs) or len(self.fnn_study_epochs) != len(self.fnn_lrs):
            raise ParameterError(f"parameters 'fnn_epochs' {self.fnn_epochs} and 'fnn_study_epochs' "
                                 f"{self.fnn_study_epochs} need one entry per rate of 'fnn_lrs' {self.fnn_lrs}")
        for name in ("lnn_epochs", "study_epochs", "fnn_epochs", "fnn_study_epochs"):
            if sum(getattr(self, name)) < 1:
                raise ParameterError(f"parameter {name!r} must train at least one epoch, got {getattr(self, name)}")
        for kind in ("train", "test"):
            L, trim = getattr(self, f"{kind}_duration"), getattr(self, f"{kind}_trim")
            if L - 2 * trim < 0.5:
                raise ParameterError(f"parameter '{kind}_trim' = {trim:g} s leaves less than 0.5 s of the "
                                     f"{L:g} s '{kind}_duration' after dropping both ends")
        if self.track_duration - 2 * self.track_trim < 0.5:
            raise ParameterError(f"parameter 'track_trim' = {self.track_trim:g} s leaves less than 0.5 s of "
                                 f"'track_duration' = {self.track_duration:g} s")
        if self.store_every * 2 * self.cutoff_hz * 1e-4 > 1:
            raise ParameterError(f"parameter 'store_every' = {self.store_every} samples at 1e-4 s is slower "
                                 f"than twice 'cutoff_hz' = {self.cutoff_hz:g} Hz (the derivatives would alias)")


PROFILES = {
    "ci": dict(train_duration=2.0, train_trim=0.4, test_duration=1.5, test_trim=0.4, store_every=10,
               wb_samples=1000, lnn_samples=1200, lnn_layers=2, lnn_neurons=16, lnn_seeds=2,
               lnn_epochs=(2, 1, 1), study_seeds=2, study_epochs=(1, 1, 0), size_layers=(1, 2),
               size_neurons=(8,), sample_counts=(300, 1200), act_layers=2, act_neurons=8, fnn_samples=2000, fnn_seeds=2,
               fnn_epochs=(2, 1), fnn_study_samples=1000, fnn_study_epochs=(1, 1), fnn_study_seeds=2,
               fnn_act_layers=2, fnn_act_neurons=8, fnn_size_layers=(2,), fnn_size_neurons=(8, 32), fnn_sample_counts=(500, 2000),
               track_duration=1.0, track_trim=0.2, progress=False),
    "paper": dict(train_duration=120.0, train_trim=20.0, test_duration=40.0, test_trim=10.0,
                  wb_samples=7200, lnn_samples=20000, lnn_layers=8, lnn_neurons=32, lnn_seeds=10,
                  lnn_epochs=(40, 10, 10), study_seeds=10, study_epochs=(40, 10, 10),
                  size_layers=(2, 4, 6, 8, 10), size_neurons=(16, 32, 64),
                  sample_counts=(5000, 10000, 20000, 50000), act_layers=6, act_neurons=32,
                  fnn_act_layers=3, fnn_act_neurons=16, fnn_samples=200000, fnn_seeds=3,
                  fnn_epochs=(100, 50), fnn_study_samples=50000, fnn_study_epochs=(100, 50),
                  fnn_study_seeds=3, fnn_size_layers=(2, 3, 4), fnn_size_neurons=(8, 16, 32, 64),
                  fnn_sample_counts=(10000, 20000, 50000, 100000, 200000), track_duration=40.0,
                  track_trim=5.0),
}

def _stream(P: Params, *key: int) -> np.random.Generator:
    """An independent random stream for each use (paths, splits, subsets)."""
    return np.random.default_rng(np.random.SeedSequence(P.seed, spawn_key=(1,) + key))


# == data (section 3.1) ==========================================================================
@dataclass(frozen=True)
class Spec:
    """One simulated run: which path, how long, its offset group and (closed loop) its feedforward."""

    kind: str            # "train", "test" or "track"
    index: int
    wavelength: float    # s
    duration: float      # s
    trim: float          # s dropped at each end
    group: int           # offset group of the plant
    seed: int            # path seed (a SeedSequence entropy)


def train_specs(P: Params) -> list[Spec]:
    return [Spec("train", i, lam, P.train_duration, P.train_trim, g, P.seed)
            for i, (lam, g) in enumerate(zip(TRAIN_WAVELENGTHS, TRAIN_GROUPS))]


def test_specs(P: Params) -> list[Spec]:
    return [Spec("test", i, lam, P.test_duration, P.test_trim, TEST_GROUP, P.seed)
            for i, lam in enumerate(TEST_WAVELENGTHS)]


def track_spec(P: Params) -> Spec:
    return Spec("track", 0, TRACK_WAVELENGTH, P.track_duration, P.track_trim, TEST_GROUP, P.seed)


_KIND = {"train": 0, "test": 1, "track": 2}


def end_effector_path(spec: Spec, amplitude: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The reference (t (N,), xy (N, 2) m): eq. 5 non-periodic smooth random functions for x and y,
    each scaled to a peak of ``amplitude``; its own seed per (kind, index)."""
    from ..trajectories import scale_to, smooth_random_nonperiodic

    n = int(round(spec.duration / dt))
    t = np.arange(n) * dt
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(1, 0, _KIND[spec.kind], spec.index)))
    f = smooth_random_nonperiodic(t, spec.wavelength, length=spec.duration, n_channels=2, rng=rng)
    return t, scale_to(f, amplitude)


def process(raw: Dataset, dt: float, cutoff_hz: float, trim: float, every: int) -> Dataset:
    """Section 3.1's processing of one recorded run.

    q̇ and q̈ from the encoder angles by a zero-phase low-pass (Butterworth, ``cutoff_hz``) and
    central differences; then ``trim`` s dropped at each end (the paper's 200,000 samples) and
    every ``every``-th sample kept. q and F are the measured ones (unfiltered). Extras kept:
    xy, q_ref, F_ff, F_fb (when recorded) at the same samples.
    """
    from ..signals import lowpass

    n = len(raw)
    k = int(round(trim / dt))
    if n - 2 * k < 3:
        raise ValueError(f"trim {trim} s leaves {n - 2 * k} of {n} samples")
    qf = lowpass(raw.q, cutoff_hz, 1.0 / dt)
    qd = np.gradient(qf, dt, axis=0, edge_order=2)
    qdd = np.gradient(qd, dt, axis=0, edge_order=2)
    sl = slice(k, n - k, every)
    extras = {name: np.asarray(v)[sl] for name, v in raw.extras.items()}
    return Dataset(t=raw.t[sl], q=raw.q[sl], qd=qd[sl], qdd=qdd[sl], tau=raw.tau[sl], extras=extras,
                   meta=dict(raw.meta))


def _plant(plant_params=None):
    from ..plants.flexure import FlexurePlant

    return FlexurePlant(plant_params) if plant_params is not None else FlexurePlant()


def _plant_code():
    from ..plants import flexure
    from .. import signals, trajectories

    return (flexure, signals, trajectories)


def _data_key(spec: Spec, P: Params, plant) -> dict:
    return {"plant": asdict(plant.params), "spec": asdict(spec), "amplitude": P.amplitude,
            "cutoff_hz": P.cutoff_hz, "store_every": P.store_every, "pipeline": PIPELINE}


def _simulate_task(item) -> Dataset:
    """One training or test run (a worker's task): path, rigid IK, PD tracking, processing."""
    spec, P = item
    plant = _plant()
    dt = plant.params.dt
    t, xy = end_effector_path(spec, P.amplitude, dt)
    q_ref = plant.reference(xy)
    raw = plant.run(q_ref, offset_group=spec.group, progress=False)
    ds = process(raw, dt, P.cutoff_hz, spec.trim, P.store_every)
    ds.extras["group"] = np.full(len(ds), spec.group, dtype=int)
    ds.extras["set"] = np.full(len(ds), spec.index, dtype=int)
    ds.meta.update({"kind": spec.kind, "index": spec.index, "wavelength": spec.wavelength})
    return ds


def _cached_task(item) -> Dataset:
    spec, P = item
    plant = _plant()
    return Cache(P.data_dir or None).dataset(f"{NAME}/{spec.kind}", _data_key(spec, P, plant),
                                             lambda: _simulate_task(item), code=_plant_code())


def simulate(specs: list[Spec], P: Params) -> list[Dataset]:
    """The processed runs of ``specs``: read from the cache (under ``data/``), the missing ones
    simulated in parallel (``parallel.map``, each task storing its run in the cache)."""
    plant = _plant()
    cache = Cache(P.data_dir or None)
    out = [cache.load(f"{NAME}/{s.kind}", _data_key(s, P, plant), _plant_code()) for s in specs]
    out = [None if a is None else Dataset.from_arrays(a) for a in out]
    missing = [i for i, d in enumerate(out) if d is None]
    if missing:
        made = parallel.map(_cached_task, [(specs[i], P) for i in missing], jobs=None if len(missing) > 1 else 1,
                            desc=f"simulating {len(missing)} runs" if P.progress else None)
        for i, d in zip(missing, made):
            out[i] = d
    return out


def concat(sets: list[Dataset]) -> Dataset:
    """The data sets one after another (as Fig. 3 shows them), extras kept."""
    keys = set.intersection(*(set(d.extras) for d in sets))
    return Dataset(t=np.concatenate([d.t for d in sets]), q=np.vstack([d.q for d in sets]),
                   qd=np.vstack([d.qd for d in sets]), qdd=np.vstack([d.qdd for d in sets]),
                   tau=np.vstack([d.tau for d in sets]),
                   extras={k: np.concatenate([d.extras[k] for d in sets]) for k in sorted(keys)})


def subsample(n_total: int, n: int) -> np.ndarray:
    """``n`` evenly spaced sample indices of ``n_total`` (every (n_total/n)-th: the paper's
    "every 1000th" and "every 400th"); all of them when n >= n_total."""
    if n >= n_total:
        return np.arange(n_total)
    return np.unique(np.floor(np.arange(n) * (n_total / n)).astype(int))


def validation_labels(n_total: int, P: Params) -> np.ndarray:
    """One shuffled train/validation label per stored sample (True: validation), drawn once, so
    every model trains only on samples no other model is validated on."""
    n_val = int(round(P.val_fraction * n_total))
    lab = np.zeros(n_total, dtype=bool)
    lab[_stream(P, 2).permutation(n_total)[:n_val]] = True
    return lab


@dataclass
class Subset:
    """Training and validation indices (into the concatenated data) of one model's samples."""

    train: np.ndarray
    val: np.ndarray

    @property
    def all(self) -> np.ndarray:
        return np.sort(np.concatenate([self.train, self.val]))


def split_subset(n_total: int, n: int, labels: np.ndarray, rng: np.random.Generator | None = None) -> Subset:
    """``n`` evenly spaced samples, split by the global labels; each part shuffled by ``rng``."""
    idx = subsample(n_total, n)
    tr, va = idx[~labels[idx]], idx[labels[idx]]
    if rng is not None:
        tr, va = rng.permutation(tr), rng.permutation(va)
    return Subset(tr, va)


def features(ds: Dataset, idx=None, cols=("q", "qd", "qdd")) -> np.ndarray:
    X = ds.features(cols)
    return X if idx is None else X[idx]


# == errors =====================================================================================
def mae(y, yhat, axis=0) -> np.ndarray:
    """Mean absolute error per channel (axis 0 = samples), N."""
    return np.mean(np.abs(np.asarray(y) - np.asarray(yhat)), axis=axis)


def offset_corrected_mae(y, yhat) -> np.ndarray:
    """Section 3.5's MAE "after accounting for the offset": the mean error of each channel over the
    trajectory removed first. Per channel, N."""
    e = np.asarray(y) - np.asarray(yhat)
    return np.mean(np.abs(e - e.mean(axis=0)), axis=0)


# == white box (sections 2.2, 3.2) ===============================================================
def offset_columns(groups: np.ndarray) -> np.ndarray:
    """The 2×2 offset columns (N, 2, 4): column 2g + c is 1 in row c (F_x, F_y) of a sample of
    group g."""
    groups = np.asarray(groups, dtype=int)
    if np.any((groups < 0) | (groups > 1)):
        raise ValueError(f"offset groups must be 0 or 1, got {np.unique(groups)}")
    out = np.zeros((len(groups), 2, N_OFFSET))
    for c in range(2):
        out[np.arange(len(groups)), c, 2 * groups + c] = 1.0
    return out


def white_box_regressor(phi13: np.ndarray, groups) -> np.ndarray:
    """The 17-column regressor (N, 2, 17): the plant's 13 physical columns and 4 offset columns."""
    phi13 = np.asarray(phi13, dtype=float)
    if phi13.ndim != 3 or phi13.shape[1:] != (2, N_WHITE_BOX):
        raise ValueError(f"phi13 must be (N, 2, {N_WHITE_BOX}), got {phi13.shape}")
    return np.concatenate([phi13, offset_columns(groups)], axis=2)


def stack(phi: np.ndarray, F: np.ndarray | None = None):
    """Rows of F_x then F_y of each sample: Φ (2N, p) and F (2N,)."""
    A = phi.reshape(-1, phi.shape[2])
    return A if F is None else (A, np.asarray(F, dtype=float).reshape(-1))


RESIDUAL_TOL = 0.02   # r* = fewest combinations whose residual is within 2 % of the best fit's


@dataclass
class WhiteBox:
    """The identified model: θ (17,) from r combinations of the column-scaled SVD fit
    (:func:`studylib.identification.svd_identify`); predicts F (N, 2) from the plant's 13-column
    regressor and the offset group."""

    theta: np.ndarray
    rank: int
    fit: object = field(repr=False, default=None)

    def predict(self, phi13, groups) -> np.ndarray:
        return white_box_regressor(phi13, groups) @ self.theta


def identify(phi13: np.ndarray, groups, F: np.ndarray, rank: int | None = None) -> WhiteBox:
    """Identify the 17 parameters on (phi13, groups, F); ``rank`` None takes the knee of the
    residual curve (fewest r within ``RESIDUAL_TOL`` of the best residual)."""
    from ..identification import svd_identify

    fit = svd_identify(white_box_regressor(phi13, groups), np.asarray(F, dtype=float))
    r = fit.identifiable(RESIDUAL_TOL) if rank is None else int(rank)
    return WhiteBox(theta=fit.theta(r), rank=r, fit=fit)


# == learners (sections 2.3, 3.3, 3.4) ============================================================
def lr_schedule(epochs, lrs) -> tuple[int, tuple]:
    """(total epochs, TrainConfig.lr_schedule) for ``epochs[i]`` epochs at ``lrs[i]`` in turn."""
    if len(epochs) != len(lrs):
        raise ValueError(f"one epoch count per rate: {epochs} vs {lrs}")
    sched, start = [], 0
    for e, lr in zip(epochs, lrs):
        if e > 0:
            sched.append((start, float(lr)))
        start += int(e)
    if start < 1:
        raise ValueError(f"no epochs to train: {epochs}")
    return start, tuple(sched)


def _config(epochs, lrs, batch_size: int, seed: int, progress: bool, desc: str):
    from ..trainer import TrainConfig

    total, sched = lr_schedule(epochs, lrs)
    # fused Adam: at batch 32 these nets are step-overhead bound (24 % off a 2 x 8 MLP step)
    return TrainConfig(epochs=total, batch_size=batch_size, lr=sched[0][1], lr_schedule=sched,
                       seed=seed, progress=progress, desc=desc, fused_adam=True)


@dataclass(kw_only=True)
class _Job:
    """What every training job of the study holds: the network, its schedule, its seeds and data."""

    layers: int
    neurons: int
    activation: str
    n_seeds: int
    epochs: tuple
    lrs: tuple
    batch_size: int
    seed: int
    X: np.ndarray
    y: np.ndarray
    X_val: np.ndarray
    y_val: np.ndarray
    label: str = ""
    keep_model: bool = False
    progress: bool = False


@dataclass(kw_only=True)
class LNNJob(_Job):
    """One LNN training (all its seeds batched): X (N, 6) q, q̇, q̈ of the training part, y (N, 2) F;
    optionally a common evaluation set (X_eval, y_eval) on which every seed is scored too."""

    X_eval: np.ndarray | None = None
    y_eval: np.ndarray | None = None


def make_lnn(job: LNNJob):
    from ..learners.delan import DeLaNRegressor

    seeds = range(job.seed, job.seed + job.n_seeds)
    return DeLaNRegressor(n_dof=2, hidden=(job.neurons,) * job.layers, activation=job.activation,
                          seeds=seeds, config=_config(job.epochs, job.lrs, job.batch_size, job.seed,
                                                      job.progress, f"LNN {job.label}"))


def seed_summary(maes: np.ndarray) -> dict:
    """Per-seed validation MAE (S, 2) → {mae_seeds (S,), best (index), best_mae, best_mae_xy (2,), std}."""
    maes = np.asarray(maes, dtype=float).reshape(len(maes), -1)
    total = maes.mean(axis=1)
    b = int(np.argmin(total))
    return {"mae_seeds": total.tolist(), "best": b, "best_mae": float(total[b]),
            "best_mae_xy": maes[b].tolist(), "std": float(total.std()), "mean": float(total.mean())}


def run_lnn_job(job: LNNJob) -> dict:
    """Train a job's seeds; its validation MAE per seed, the best's train MAE, and (keep_model)
    the fitted model."""
    import time

    t0 = time.perf_counter()
    model = make_lnn(job)
    model.fit(job.X, job.y, job.X_val, job.y_val)
    out = seed_summary(model.val_mae_dof_)
    out["train_mae_xy"] = np.asarray(model.train_mae_dof_[model.best_index_]).tolist()
    out["train_mae"] = float(np.mean(out["train_mae_xy"]))
    if job.X_eval is not None:
        out["eval_mae_seeds"] = [float(mae(job.y_eval, p).mean()) for p in model.predict_all(job.X_eval)]
    out["label"] = job.label
    out["train_s"] = time.perf_counter() - t0
    if job.keep_model:
        out["model"] = model
    return out


@dataclass(kw_only=True)
class FNNJob(_Job):
    """One residual-FNN configuration over several seeds (trained together, seed-batched): X (N, 4)
    q, q̇, y (N, 2) the residue F − F_LNN, and an optional separate test set."""

    X_test: np.ndarray | None = None
    y_test: np.ndarray | None = None
    x_scaler: str = "minmax"


def make_fnn(job: FNNJob):
    from ..learners import MLPRegressor

    return MLPRegressor(hidden=(job.neurons,) * job.layers, activation=job.activation, x_scaler=job.x_scaler,
                        config=_config(job.epochs, job.lrs, job.batch_size, job.seed, job.progress,
                                       f"FNN {job.label}"), seeds=range(job.seed, job.seed + job.n_seeds))


def run_fnn_job(job: FNNJob) -> dict:
    """Train the job's seeds (together): per-seed validation MAE (summary as :func:`seed_summary`),
    per-seed train and test MAE (``train_mae_seeds``, ``test_mae_seeds``), the best seed's train and
    test MAE, (keep_model) its model as a one-seed MLPRegressor and the seed-batched ``fit``."""
    import time

    t0 = time.perf_counter()
    fit = make_fnn(job).fit(job.X, job.y, job.X_val, job.y_val)
    maes = [mae(job.y_val, p) for p in fit.predict_all(job.X_val)]
    out = seed_summary(np.stack(maes))
    best = fit.for_seed(job.seed + out["best"])
    out["train_mae_xy"] = mae(job.y, best.predict(job.X)).tolist()
    out["train_mae"] = float(np.mean(out["train_mae_xy"]))
    out["train_mae_seeds"] = [float(mae(job.y, p).mean()) for p in fit.predict_all(job.X)]
    if job.X_test is not None:
        out["test_mae_xy"] = mae(job.y_test, best.predict(job.X_test)).tolist()
        out["test_mae"] = float(np.mean(out["test_mae_xy"]))
        out["test_mae_seeds"] = [float(mae(job.y_test, p).mean()) for p in fit.predict_all(job.X_test)]
    out["label"] = job.label
    out["train_s"] = time.perf_counter() - t0
    if job.keep_model:
        out["model"], out["fit"] = best, fit
    return out


def _run_job(job):
    """A worker's task: an LNN or an FNN job (torch on one thread)."""
    from ..trainer import set_seed

    set_seed(job.seed)
    return run_lnn_job(job) if isinstance(job, LNNJob) else run_fnn_job(job)


def job_key(job) -> str:
    """What makes two jobs the same training: the kind, every setting but the label and the
    bookkeeping flags, and the bytes of every array (SHA-256)."""
    import hashlib
    from dataclasses import fields

    h = hashlib.sha256(type(job).__name__.encode())
    for f in fields(job):
        if f.name in ("label", "keep_model", "progress"):
            continue
        v = getattr(job, f.name)
        h.update(f.name.encode())
        if isinstance(v, np.ndarray):
            a = np.ascontiguousarray(v)
            h.update(repr((a.dtype.str, a.shape)).encode() + a.tobytes())
        else:
            h.update(repr(v).encode())
    return h.hexdigest()


def run_jobs(jobs: list, P: Params, desc: str) -> list[dict]:
    """Jobs through ``parallel.map`` (both cores), largest first for balance; results in input order.

    Identical jobs (:func:`job_key`; e.g. the size study's 8 × 32 cell and the chosen LNN, when
    their seeds and epochs agree, as in the paper profile) train once and share the result; each
    keeps its own label."""
    from dataclasses import replace

    keys = [job_key(j) for j in jobs]
    unique: dict[str, object] = {}
    for j, k in zip(jobs, keys):
        unique[k] = replace(unique[k], keep_model=True) if k in unique and j.keep_model else unique.get(k, j)
    todo = list(unique.values())
    cost = [len(j.X) * sum(j.epochs) * j.n_seeds * (j.layers * j.neurons ** 2 if isinstance(j, LNNJob)
                                                     else 0.3 * j.layers * j.neurons ** 2 + 50)
            for j in todo]
    order = np.argsort(cost)[::-1]
    res = parallel.map(_run_job, [todo[i] for i in order], jobs=None if len(todo) > 1 else 1,
                       desc=desc if P.progress else None)
    done = {job_key(todo[i]): res[n] for n, i in enumerate(order)}
    return [done[k] | {"label": j.label} for j, k in zip(jobs, keys)]


# == the study's stages ==========================================================================
@dataclass
class Data:
    """The processed runs: the nine training sets, their concatenation and the global
    train/validation labels, and the ten test sets."""

    train: list
    test: list
    all: Dataset
    labels: np.ndarray
    test_all: Dataset


def load_data(P: Params) -> Data:
    """Simulate (or read from the cache) the nine training and ten test runs."""
    sets = simulate(train_specs(P) + test_specs(P), P)
    train, test = sets[:len(TRAIN_WAVELENGTHS)], sets[len(TRAIN_WAVELENGTHS):]
    full = concat(train)
    return Data(train=train, test=test, all=full, labels=validation_labels(len(full), P), test_all=concat(test))


def xy_of(ds: Dataset, plant) -> np.ndarray:
    """End-effector position (N, 2) m: recorded, or the rigid forward kinematics of q."""
    return np.asarray(ds.extras["xy"]) if "xy" in ds.extras else np.asarray(plant.fk(ds.q))


def white_box(data: Data, P: Params, plant) -> tuple[WhiteBox, dict]:
    """Section 3.2: identify on the training part of ``wb_samples`` evenly spaced samples; the
    singular values, the residual against r, the identifiable rank r* and the misfit ΔF at r*."""
    sub = split_subset(len(data.all), P.wb_samples, data.labels)
    d = data.all
    idx = np.sort(sub.train)
    phi = plant.regressor(d.q[idx], d.qd[idx], d.qdd[idx])
    wb = identify(phi, d.extras["group"][idx], d.tau[idx])
    every = sub.all
    dF = d.tau[every] - wb.predict(plant.regressor(d.q[every], d.qd[every], d.qdd[every]), d.extras["group"][every])
    rms_F = np.sqrt(np.mean(d.tau[every] ** 2, axis=0))
    out = {"n_samples": int(len(idx)), "singular_values": wb.fit.relative_singular_values.tolist(),
           "residual_rms": wb.fit.residual_rms.tolist(), "relative_residuals": wb.fit.relative_residuals.tolist(),
           "rank": wb.rank, "numerical_rank": wb.fit.rank,
           "misfit_rms_xy": np.sqrt(np.mean(dF ** 2, axis=0)).tolist(), "force_rms_xy": rms_F.tolist(),
           "misfit_ratio": float(np.sqrt(np.mean(dF ** 2)) / np.sqrt(np.mean(d.tau[every] ** 2))),
           "misfit_peak_ratio": float(np.abs(dF).max() / np.abs(d.tau[every]).max()),
           "misfit_peak_ratio_xy": (np.abs(dF).max(axis=0) / np.abs(d.tau[every]).max(axis=0)).tolist(),
           "theta": wb.theta.tolist()}
    return wb, out


def _lnn_job(d: Dataset, sub: Subset, P: Params, layers, neurons, activation, n_seeds, epochs,
             label, keep=False, eval_idx=None) -> LNNJob:
    return LNNJob(layers=layers, neurons=neurons, activation=activation, n_seeds=n_seeds, epochs=tuple(epochs),
                  lrs=tuple(P.lnn_lrs), batch_size=P.batch_size, seed=P.seed, X=features(d, sub.train),
                  y=d.tau[sub.train], X_val=features(d, sub.val), y_val=d.tau[sub.val], label=label,
                  keep_model=keep, X_eval=None if eval_idx is None else features(d, eval_idx),
                  y_eval=None if eval_idx is None else d.tau[eval_idx])


def inner_mask(xy: np.ndarray, P: Params) -> np.ndarray:
    """Samples inside the inner workspace: |xy| < extrap_radius · amplitude."""
    return np.linalg.norm(xy, axis=1) < P.extrap_radius * P.amplitude


def lnn_stage(data: Data, P: Params, plant) -> dict:
    """Section 3.3 in one batch of parallel jobs: the chosen LNN (``lnn_seeds``), the activation
    study, the size study, the sample-count study, and the extrapolation pair (an LNN and a
    plain FNN of the same size trained on the inner workspace only).

    Returns {"main": result with "model" and "subset", "activation": {act: result},
    "size": {(layers, neurons) label: result}, "samples": {n: result}, "extrap": {...}}.
    """
    d, lab = data.all, data.labels
    main_sub = split_subset(len(d), P.lnn_samples, lab, _stream(P, 3))
    jobs = {"main": _lnn_job(d, main_sub, P, P.lnn_layers, P.lnn_neurons, P.lnn_activation, P.lnn_seeds,
                             P.lnn_epochs, "main", keep=True)}
    for act in LNN_ACTIVATIONS:
        jobs[f"act/{act}"] = _lnn_job(d, main_sub, P, P.act_layers, P.act_neurons, act, P.study_seeds,
                                      P.study_epochs, f"{P.act_layers}x{P.act_neurons} {act}")
    for layers in P.size_layers:
        for neurons in P.size_neurons:
            jobs[f"size/{layers}x{neurons}"] = _lnn_job(d, main_sub, P, layers, neurons, "tanh", P.study_seeds,
                                                        P.study_epochs, f"{layers}x{neurons}")
    # each count is also scored on one common set, the chosen LNN's validation part (every validation
    # sample carries the global validation label, so no model of the sweep trained on it): a sweep
    # compared on one set, not each count on its own validation samples
    common = np.sort(main_sub.val)
    for n in P.sample_counts:
        sub = split_subset(len(d), n, lab, _stream(P, 4, n))
        jobs[f"samples/{n}"] = _lnn_job(d, sub, P, P.lnn_layers, P.lnn_neurons, P.lnn_activation,
                                        P.study_seeds, P.study_epochs, f"{n} samples", eval_idx=common)
    # extrapolation: the inner workspace only
    inner = np.nonzero(inner_mask(xy_of(d, plant), P))[0]
    pick = inner[subsample(len(inner), P.lnn_samples)]
    rng = _stream(P, 5)
    isub = Subset(rng.permutation(pick[~lab[pick]]), rng.permutation(pick[lab[pick]]))
    jobs["extrap/lnn"] = _lnn_job(d, isub, P, P.lnn_layers, P.lnn_neurons, P.lnn_activation, P.study_seeds,
                                  P.study_epochs, "inner LNN", keep=True)
    jobs["extrap/fnn"] = FNNJob(layers=P.lnn_layers, neurons=P.lnn_neurons, activation="tanh",
                                n_seeds=P.study_seeds, epochs=tuple(P.study_epochs), lrs=tuple(P.lnn_lrs),
                                batch_size=P.batch_size, seed=P.seed, X=features(d, isub.train),
                                y=d.tau[isub.train], X_val=features(d, isub.val), y_val=d.tau[isub.val],
                                label="inner plain FNN", keep_model=True, x_scaler="standard")
    names = list(jobs)
    res = dict(zip(names, run_jobs([jobs[k] for k in names], P, "LNN trainings")))
    out = {"main": res["main"] | {"subset": main_sub},
           "activation": {k.split("/", 1)[1]: v for k, v in res.items() if k.startswith("act/")},
           "size": {k.split("/", 1)[1]: v for k, v in res.items() if k.startswith("size/")},
           "samples": {int(k.split("/", 1)[1]): v for k, v in res.items() if k.startswith("samples/")},
           "extrap": {"lnn": res["extrap/lnn"], "fnn": res["extrap/fnn"], "n_inner_train": int(len(isub.train))}}
    out["samples_train"] = {n: int(len(jobs[f"samples/{n}"].X)) for n in P.sample_counts}
    # the nominal training part of each count (the paper's "14,000 or 35,000 samples" are 70 % of 20,000
    # and 50,000): the sweep's x in the claim, where the evenly spaced subsets give 14,036 or 34,980
    out["samples_nominal"] = {n: int(round(n * (1 - P.val_fraction))) for n in P.sample_counts}
    out["n_eval"] = int(len(common))
    out["main_layers"], out["main_neurons"] = P.lnn_layers, P.lnn_neurons
    return out


def lnn_force(model, d: Dataset, idx=None) -> np.ndarray:
    return model.predict(features(d, idx))


def fnn_stage(data: Data, P: Params, lnn_model) -> dict:
    """Section 3.4: the FNN on the LNN's residue, inputs (q, q̇) scaled to [-1, 1]: the chosen net
    (``fnn_seeds``), the activation and size studies (judged also on the ten test sets) and
    Fig. 4's sample counts. Returns {"main": result with "model" and "subset", "activation",
    "size", "samples"}."""
    d, lab = data.all, data.labels
    resid = d.tau - lnn_force(lnn_model, d)
    t = data.test_all
    X_test, r_test = features(t, None, ("q", "qd")), t.tau - lnn_force(lnn_model, t)

    def job(n, layers, neurons, act, n_seeds, epochs, label, keep=False, key=0):
        sub = split_subset(len(d), n, lab, _stream(P, 6, key))
        return FNNJob(layers=layers, neurons=neurons, activation=act, n_seeds=n_seeds, epochs=tuple(epochs),
                      lrs=tuple(P.fnn_lrs), batch_size=P.batch_size, seed=P.seed,
                      X=features(d, sub.train, ("q", "qd")), y=resid[sub.train],
                      X_val=features(d, sub.val, ("q", "qd")), y_val=resid[sub.val], X_test=X_test, y_test=r_test,
                      label=label, keep_model=keep), sub

    jobs, subs = {}, {}
    jobs["main"], subs["main"] = job(P.fnn_samples, P.fnn_layers, P.fnn_neurons, "tanh", P.fnn_seeds, P.fnn_epochs,
                                     "main", keep=True)
    for act in FNN_ACTIVATIONS:
        jobs[f"act/{act}"], _ = job(P.fnn_study_samples, P.fnn_act_layers, P.fnn_act_neurons, act,
                                    P.fnn_study_seeds, P.fnn_study_epochs, f"{act}", key=1)
    for layers in P.fnn_size_layers:
        for neurons in P.fnn_size_neurons:
            jobs[f"size/{layers}x{neurons}"], _ = job(P.fnn_study_samples, layers, neurons, "tanh",
                                                      P.fnn_study_seeds, P.fnn_study_epochs,
                                                      f"{layers}x{neurons}", key=1)
    for n in P.fnn_sample_counts:
        jobs[f"samples/{n}"], _ = job(n, P.fnn_layers, P.fnn_neurons, "tanh", P.fnn_study_seeds,
                                      P.fnn_study_epochs, f"{n} samples", key=2 + n)
    names = list(jobs)
    res = dict(zip(names, run_jobs([jobs[k] for k in names], P, "FNN trainings")))
    return {"main": res["main"] | {"subset": subs["main"]},
            "activation": {k.split("/", 1)[1]: v for k, v in res.items() if k.startswith("act/")},
            "size": {k.split("/", 1)[1]: v for k, v in res.items() if k.startswith("size/")},
            "samples": {int(k.split("/", 1)[1]): v for k, v in res.items() if k.startswith("samples/")},
            "main_layers": P.fnn_layers, "main_neurons": P.fnn_neurons}


class Combined:
    """LNN + residual FNN: F = F_LNN(q, q̇, q̈) + F_FNN(q, q̇)."""

    def __init__(self, lnn, fnn):
        self.lnn, self.fnn = lnn, fnn

    def predict_xyz(self, q, qd, qdd) -> np.ndarray:
        return self.lnn.predict(np.hstack([q, qd, qdd])) + self.fnn.predict(np.hstack([q, qd]))

    def predict(self, d: Dataset, idx=None) -> np.ndarray:
        sl = slice(None) if idx is None else idx
        return self.predict_xyz(d.q[sl], d.qd[sl], d.qdd[sl])


def combined_per_seed(lnn: dict, fnn: dict) -> list[Combined]:
    """LNN+FNN for each seed of the chosen FNN, all on the chosen LNN (the best of its seeds, as the
    paper selects it, and the one the FNN's residue came from): the seeds behind the intervals of the
    Table 1, offline-test and closed-loop claims. Index ``fnn["main"]["best"]`` is the paper's pick."""
    fit = fnn["main"]["fit"]
    return [Combined(lnn["main"]["model"], fit.for_seed(s)) for s in fit.seeds]


def _net_list(nets) -> list[Combined]:
    return [nets] if isinstance(nets, Combined) else list(nets)


def _forces(nets: list[Combined], q, qd, qdd) -> list[np.ndarray]:
    """Each net's F (N, 2); the LNN part computed once where the nets share their LNN."""
    X = np.hstack([q, qd, qdd])
    shared = all(n.lnn is nets[0].lnn for n in nets)
    base = nets[0].lnn.predict(X) if shared else None
    return [(base if shared else n.lnn.predict(X)) + n.fnn.predict(np.hstack([q, qd])) for n in nets]


def wb_force(wb: WhiteBox, plant, d: Dataset, idx=None, group=None) -> np.ndarray:
    sl = slice(None) if idx is None else idx
    groups = d.extras["group"][sl] if group is None else np.full(len(d.q[sl]), group)
    return wb.predict(plant.regressor(d.q[sl], d.qd[sl], d.qdd[sl]), groups)


def _table1_row(y_tr, f_tr, y_va, f_va) -> dict:
    tr, va = mae(y_tr, f_tr), mae(y_va, f_va)
    return {"train_mae": float(tr.mean()), "val_mae_x": float(va[0]), "val_mae_y": float(va[1]),
            "val_mae": float(va.mean())}


def table1(data: Data, lnn: dict, nets, wb: WhiteBox, plant, best: int = 0) -> dict:
    """Table 1 on the LNN's own training and validation samples, for the three models:
    {model: {train_mae, val_mae_x, val_mae_y, val_mae}} (N), LNN+FNN with ``nets[best]``; the same
    entries per seed of ``nets`` (lists) under "LNN+FNN per seed"; the peak |F| (and per channel) for
    scale."""
    d, sub = data.all, lnn["main"]["subset"]
    nets = _net_list(nets)
    y_tr, y_va = d.tau[sub.train], d.tau[sub.val]
    out = {"LNN": _table1_row(y_tr, lnn_force(lnn["main"]["model"], d, sub.train),
                              y_va, lnn_force(lnn["main"]["model"], d, sub.val))}
    f_tr = _forces(nets, d.q[sub.train], d.qd[sub.train], d.qdd[sub.train])
    f_va = _forces(nets, d.q[sub.val], d.qd[sub.val], d.qdd[sub.val])
    rows = [_table1_row(y_tr, a, y_va, b) for a, b in zip(f_tr, f_va)]
    out["LNN+FNN"] = rows[best]
    out["white box"] = _table1_row(y_tr, wb_force(wb, plant, d, sub.train), y_va, wb_force(wb, plant, d, sub.val))
    out["LNN+FNN per seed"] = {k: [r[k] for r in rows] for k in rows[0]}
    out["peak_force"] = float(np.abs(d.tau[sub.all]).max())
    out["peak_force_xy"] = np.abs(d.tau[sub.all]).max(axis=0).tolist()
    return out


def offline_test(data: Data, nets, wb: WhiteBox, plant, best: int = 0) -> dict:
    """Section 3.5: offset-corrected MAE of both models on each test set, and their averages; the
    networks are ``nets[best]`` in the per-set rows, and every seed's average is in ``nn_mae_seeds``."""
    nets = _net_list(nets)
    rows, per_seed = [], []
    for ds in data.test:
        F = _forces(nets, ds.q, ds.qd, ds.qdd)
        per_seed.append([float(offset_corrected_mae(ds.tau, f).mean()) for f in F])
        w = offset_corrected_mae(ds.tau, wb_force(wb, plant, ds, group=TEST_GROUP))
        off = (ds.tau - F[best]).mean(axis=0)
        rows.append({"wavelength": ds.meta["wavelength"], "nn": per_seed[-1][best], "wb": float(w.mean()),
                     "nn_offset_xy": off.tolist(), "nn_plain": float(mae(ds.tau, F[best]).mean())})
    nn_mean = float(np.mean([r["nn"] for r in rows]))
    wb_mean = float(np.mean([r["wb"] for r in rows]))
    return {"sets": rows, "nn_mae": nn_mean, "wb_mae": wb_mean, "ratio": nn_mean / wb_mean,
            "nn_mae_seeds": np.mean(per_seed, axis=0).tolist()}


def extrapolation(data: Data, lnn: dict, plant, P: Params) -> dict:
    """The paper's motivation tested: the inner-trained LNN and plain FNN on the test sets, inside
    and outside the inner workspace. {model: {inner_mae, outer_mae, growth}} of the best seed (by
    validation MAE), and the same per seed (lists: ``inner_mae_seeds``, ``outer_mae_seeds``,
    ``growth_seeds``)."""
    t = data.test_all
    inner = inner_mask(xy_of(t, plant), P)
    X = features(t)
    out = {"n_inner": int(inner.sum()), "n_outer": int((~inner).sum()), "radius_m": P.extrap_radius * P.amplitude}
    for name in ("lnn", "fnn"):
        res = lnn["extrap"][name]
        every = res["model"].predict_all(X) if name == "lnn" else res["fit"].predict_all(X)
        mi = [float(mae(t.tau[inner], y[inner]).mean()) for y in every]
        mo = [float(mae(t.tau[~inner], y[~inner]).mean()) for y in every]
        b = res["best"]
        out[name] = {"inner_mae": mi[b], "outer_mae": mo[b], "growth": mo[b] / mi[b], "inner_mae_seeds": mi,
                     "outer_mae_seeds": mo, "growth_seeds": [o / i for o, i in zip(mo, mi)]}
    return out


# == closed loop (section 3.6) ====================================================================
def reference_track(P: Params, plant):
    """The λ = 4.0 reference in actuator angles: (t, q_ref, q̇_ref, q̈_ref) at the plant's step."""
    dt = plant.params.dt
    t, xy = end_effector_path(track_spec(P), P.amplitude, dt)
    q_ref = np.asarray(plant.reference(xy))
    qd = np.gradient(q_ref, dt, axis=0, edge_order=2)
    return t, q_ref, qd, np.gradient(qd, dt, axis=0, edge_order=2)


CONTROLLERS = {"pd": "PD alone", "pd_wb": "PD + white-box FF", "pd_nn": "PD + LNN+FNN FF"}


def _track_task(item) -> dict:
    q_ref, ff, group, trim, dt = item
    plant = _plant()
    raw = plant.run(q_ref, feedforward=ff, offset_group=group, progress=False)
    k = int(round(trim / dt))
    sl = slice(k, len(raw) - k)
    e = raw.q[sl] - q_ref[sl]
    F_ff = np.asarray(raw.extras["F_ff"])[sl]
    F_fb = np.asarray(raw.extras["F_fb"])[sl]
    every = max(1, len(raw) // 4000)
    return {"rms_error_xy": np.sqrt(np.mean(e ** 2, axis=0)).tolist(), "rms_error": float(np.sqrt(np.mean(e ** 2))),
            "rms_ff_xy": np.sqrt(np.mean(F_ff ** 2, axis=0)).tolist(),
            "rms_fb_xy": np.sqrt(np.mean(F_fb ** 2, axis=0)).tolist(),
            "trace": {"t": raw.t[::every], "q": raw.q[::every], "q_ref": q_ref[::every],
                      "F_ff": np.asarray(raw.extras["F_ff"])[::every], "F_fb": np.asarray(raw.extras["F_fb"])[::every]}}


def _loop_ratios(run: dict, pd: dict) -> None:
    run["reduction"] = 1 - run["rms_error"] / pd["rms_error"]
    fb = float(np.sqrt(np.mean(np.square(run["rms_fb_xy"]))))
    ff_ = float(np.sqrt(np.mean(np.square(run["rms_ff_xy"]))))
    run["fb_over_ff"] = fb / ff_ if ff_ > 0 else float("inf")


def closed_loop(P: Params, plant, wb: WhiteBox, nets, best: int = 0) -> dict:
    """PD alone, PD + white-box FF and PD + LNN+FNN FF on the λ = 4.0 reference, in the
    simulator (the runs in parallel), the LNN+FNN once per net of ``nets`` (one per FNN seed).
    Per controller: RMS tracking error (rad), RMS of F_ff and F_fb (N) over the run without
    ``track_trim`` at each end, and a decimated trace; "pd_nn" is ``nets[best]``'s run, and
    "pd_nn_seeds" holds every net's reduction, F_fb/F_ff ratio and RMS error (lists)."""
    nets = _net_list(nets)
    t, q, qd, qdd = reference_track(P, plant)
    ffs = [None, wb.predict(plant.regressor(q, qd, qdd), np.full(len(q), TEST_GROUP))] + _forces(nets, q, qd, qdd)
    dt = plant.params.dt
    res = parallel.map(_track_task, [(q, ff, TEST_GROUP, P.track_trim, dt) for ff in ffs],
                       desc="closed loop" if P.progress else None)
    out = {"pd": res[0], "pd_wb": res[1], "pd_nn": res[2 + best]}
    for run in res[1:]:
        _loop_ratios(run, res[0])
    seeds = res[2:]
    for k, r in enumerate(seeds):
        if k != best:
            r.pop("trace")
    out["pd_nn_seeds"] = {key: [r[key] for r in seeds] for key in ("reduction", "fb_over_ff", "rms_error")}
    return out


# == the scorecard ================================================================================
# Every test below is declared before any run. Where the paper gives a number it is quoted; where it
# gives only words ("hardly changes", "much smaller") the number is ours, chosen when the study was
# first written and never moved after a result.
FLAT = 0.15       # "increases" / "hardly changes" / "clearly advantageous" (§3.3, §3.4): a change beyond
                  # 15 % of the curve's value counts as a change (the paper gives no number)
FB_SMALL = 0.2    # §3.6 "significantly smaller than the estimated feedforward": RMS F_fb / RMS F_ff
                  # below 0.2 (the paper gives no number)
REDUCTION = 0.90  # §3.6 "reduce the tracking error with more than 90%"
VAL_PERCENT = 0.02  # §3.4, Table 1 "the errors in both forces are comparable and are below 2%"
MISFIT = 0.10     # §3.2 "The force misfit is less than about 10% compared to the actual force"
LNN_FLAT_FROM, LNN_FLAT_TO = 14_000, 35_000  # §3.3 "hardly changes when using 14,000 or 35,000 samples"

CLAIMS = (
    claims_engine.Threshold(
        "wb_identifiable",
        f"At most 12 of the white box's 17 parameters (13 physical, 2×2 offsets) are identifiable: with more "
        f"than r* combinations the residual stays within {RESIDUAL_TOL:.0%} of the full fit's (§3.2)",
        paper_value=12, op="<=", threshold=12),
    claims_engine.Every(
        "wb_misfit_10pct",
        "The white box's force misfit is less than about 10 % of the force, on each actuator force "
        "(§3.2, Fig. 3: peak |ΔF| over peak |F|)",
        paper_value=MISFIT, op="<", threshold=MISFIT),
    claims_engine.Choice(
        "lnn_tanh_preferred",
        "Of softplus, sigmoid, ReLU and tanh on a 6 × 32 LNN, tanh is the one to prefer (§3.3): its seeds "
        "give the lowest validation MAE, beyond the seed spread",
        paper_value="tanh", expected="tanh", better="lower"),
    claims_engine.Choice(
        "lnn_size_8x32",
        "Of the LNN size grid (tanh), 8 hidden layers of 32 neurons give the lowest validation MAE (§3.3)",
        paper_value="8x32", expected="8x32", better="lower"),
    claims_engine.Trend(
        "lnn_flat_above_14k",
        f"The LNN's MAE rises when fewer than 14,000 training samples are used and hardly changes from "
        f"14,000 to 35,000 (§3.3; a change is one beyond ±{FLAT:.0%}; every count scored on one common "
        "validation set)",
        paper_value=[LNN_FLAT_FROM, LNN_FLAT_TO], shape="levels_off", direction="decreasing",
        knee=LNN_FLAT_FROM, tol=FLAT, relative=True),
    claims_engine.Every(
        "fnn_large_overfits",
        "Large FNNs overfit (§3.4): the grid's largest net has a lower training and validation MAE than the "
        "chosen net but a higher MAE on the separate test trajectories (each a per-seed difference, "
        "positive when the claim's side holds)",
        paper_value="lower train/validation MAE, higher test MAE", op=">", threshold=0.0),
    claims_engine.Choice(
        "fnn_tanh_preferred",
        "Of the activations §3.3 names (softplus, sigmoid, ReLU, tanh), tanh is the one to prefer for the "
        "3 × 16 residual FNN (§3.4): its seeds give the lowest validation MAE, beyond the seed spread",
        paper_value="tanh", expected="tanh", better="lower"),
    claims_engine.Trend(
        "fnn_more_samples_help",
        f"More samples help the FNN (§3.4, Fig. 4): its MAE on the test trajectories falls by more than "
        f"{FLAT:.0%} from the fewest samples to the most",
        paper_value="MAE falls with samples", shape="decreasing", tol=FLAT, relative=True),
    claims_engine.Every(
        "table1_lnn_fnn_best",
        "Table 1: adding the FNN lowers the LNN's validation MAE, and LNN+FNN's is below the white box's "
        "(per-seed differences, positive when LNN+FNN is lower)",
        paper_value="LNN+FNN lowest", op=">", threshold=0.0),
    claims_engine.Every(
        "table1_below_2pct",
        "Table 1: the LNN+FNN validation MAE of each force is below 2 % (of that force's peak |F|)",
        paper_value=VAL_PERCENT, op="<", threshold=VAL_PERCENT),
    claims_engine.Order(
        "test_nn_below_wb",
        "On the ten test trajectories the networks' offset-corrected MAE is below the white box's (§3.5)",
        paper_value=[0.0505, 0.0794], names=("LNN+FNN", "white box")),
    claims_engine.Every(
        "ff_cuts_error_90pct",
        "Both feedforwards, white box and LNN+FNN, cut the RMS tracking error by more than 90 % against PD "
        "alone (§3.6)",
        paper_value=REDUCTION, op=">", threshold=REDUCTION),
    claims_engine.Threshold(
        "fb_much_smaller",
        f"With the LNN+FNN feedforward the feedback force is much smaller than the feedforward (§3.6, "
        f"Fig. 6; RMS F_fb / RMS F_ff below {FB_SMALL:g})",
        paper_value="much smaller (Fig. 6)", op="<", threshold=FB_SMALL),
    claims_engine.Order(
        "lnn_extrapolates_better",
        "Beyond the paper (its motivation, not a result it reports): trained on the inner workspace only, "
        "the LNN's error grows less outside it than a plain FNN's of the same size (growth = outer MAE / "
        "inner MAE on the test trajectories)",
        beyond=True, names=("LNN", "plain FNN")),
)
_C = {c.id: c for c in CLAIMS}

STUDY = Study(
    name=NAME,
    title="Lagrangian network + residual FNN feedforward for a 2-DOF flexure manipulator",
    citation="Feedforward Control for a Manipulator with Flexure Joints Using a Lagrangian Neural "
             "Network; shared/seeds/01_lnn_feedforward_flexure_manipulator.txt",
    params=Params,
    profiles=PROFILES,
    claims=CLAIMS,
)


def _n_weights(label: str) -> int:
    """Rough size of an "LxN" net (hidden-to-hidden weights dominate): L·N²."""
    layers, neurons = (int(x) for x in label.split("x"))
    return layers * neurons ** 2


def _g(x) -> str:
    return f"{x:.3g}"


def _seeds_text(xs) -> str:
    return "/".join(f"{x:.3g}" for x in xs)


def _activation_note(res: dict) -> str:
    lowest = min(res, key=lambda a: res[a]["best_mae"])
    steady = min(res, key=lambda a: res[a]["std"])
    return ("Validation MAE per seed (N): " + "; ".join(f"{a} {_seeds_text(v['mae_seeds'])}" for a, v in res.items())
            + f". The paper's own reading (best of the seeds, then the smallest std) has no interval: here the "
            f"lowest best-of-seeds MAE is {lowest}'s ({_g(res[lowest]['best_mae'])} N) and the smallest std "
            f"{steady}'s ({res[steady]['std']:.2g} N).")


def claims(wbm: dict, lnn: dict, fnn: dict, t1: dict, test: dict, cl: dict, ex: dict) -> list:
    """The scorecard: one engine verdict per declared claim (``CLAIMS``), from the stages' results;
    the learned models' quantities per seed (lists), so the engine gives each its interval."""
    out = []
    # -- white box (deterministic)
    r = wbm["rank"]
    out.append(_C["wb_identifiable"].evaluate(r, note=(
        f"r* = {r}; singular values of the column-scaled Φ relative to the largest: smallest "
        f"{min(wbm['singular_values']):.2g}; residual RMS at r*: {wbm['residual_rms'][r - 1]:.3g} N, with all 17: "
        f"{wbm['residual_rms'][-1]:.3g} N.")))
    peak = wbm["misfit_peak_ratio_xy"]
    out.append(_C["wb_misfit_10pct"].evaluate({"F_x": peak[0], "F_y": peak[1]}, note=(
        f"RMS ΔF / RMS F = {wbm['misfit_ratio']:.3g}. The paper calls its misfit somewhat larger than it "
        "expected; the claim is the bound it states, and how far below it ours lies says how much smaller our "
        "plant's unmodelled effects are than the real set-up's.")))
    # -- LNN side studies (per seed, same data and seeds within a grid: paired)
    act = lnn["activation"]
    out.append(_C["lnn_tanh_preferred"].evaluate({a: v["mae_seeds"] for a, v in act.items()},
                                                 note=_activation_note(act)))
    size = lnn["size"]
    out.append(_C["lnn_size_8x32"].evaluate({k: v["mae_seeds"] for k, v in size.items()}, note=(
        "Validation MAE per seed (N): " + "; ".join(f"{k} {_seeds_text(v['mae_seeds'])}" for k, v in size.items())
        + ". The paper reads the best of 10 seeds; the engine compares the seeds' means with their interval.")))
    smp, nominal = lnn["samples"], lnn["samples_nominal"]
    curve = {nominal[n]: smp[n]["eval_mae_seeds"] for n in sorted(smp)}
    out.append(_C["lnn_flat_above_14k"].evaluate(curve, note=(
        f"MAE per seed on the common validation set ({lnn['n_eval']} samples) by training samples: "
        + "; ".join(f"{lnn['samples_train'][n]} {_seeds_text(smp[n]['eval_mae_seeds'])} N" for n in sorted(smp))
        + " (x is the nominal 70 % of each count).")))
    # -- FNN side studies
    fs = fnn["size"]
    chosen = f"{fnn['main_layers']}x{fnn['main_neurons']}"
    largest = max(fs, key=_n_weights)
    if chosen in fs and largest != chosen:
        a, b = fs[largest], fs[chosen]
        items = {"training (chosen − large)": list(np.subtract(b["train_mae_seeds"], a["train_mae_seeds"])),
                 "validation (chosen − large)": list(np.subtract(b["mae_seeds"], a["mae_seeds"])),
                 "test (large − chosen)": list(np.subtract(a["test_mae_seeds"], b["test_mae_seeds"]))}
        note = (f"Largest {largest} vs chosen {chosen}, mean over seeds (N): training "
                f"{_g(np.mean(a['train_mae_seeds']))} vs {_g(np.mean(b['train_mae_seeds']))}, validation "
                f"{_g(np.mean(a['mae_seeds']))} vs {_g(np.mean(b['mae_seeds']))}, test {_g(np.mean(a['test_mae_seeds']))} "
                f"vs {_g(np.mean(b['test_mae_seeds']))}. Each is a residue of the chosen LNN; train and validation "
                "on the same study subset, test on the ten test trajectories.")
    else:
        items, note = {}, f"The grid has no net larger than the chosen {chosen} beside it."
    out.append(_C["fnn_large_overfits"].evaluate(items, note=note))
    fa = fnn["activation"]
    out.append(_C["fnn_tanh_preferred"].evaluate({a: v["mae_seeds"] for a, v in fa.items()}, note=(
        _activation_note(fa) + " The paper does not list the activations it tried for the FNN; these are the four "
        "of its LNN study (§3.4 says it follows a similar procedure).")))
    fsm = fnn["samples"]
    out.append(_C["fnn_more_samples_help"].evaluate({n: fsm[n]["test_mae_seeds"] for n in sorted(fsm)}, note=(
        "Test MAE per seed by samples (N): " + "; ".join(f"{n} {_seeds_text(fsm[n]['test_mae_seeds'])}"
                                                       for n in sorted(fsm))
        + ". Test, not validation: the ten test trajectories are one set for every count, where each count's "
        "validation samples are its own.")))
    # -- Table 1: the chosen LNN (best of its seeds) with each seed of the chosen FNN
    seeds = t1["LNN+FNN per seed"]
    L, W = t1["LNN"]["val_mae"], t1["white box"]["val_mae"]
    out.append(_C["table1_lnn_fnn_best"].evaluate(
        {"LNN − LNN+FNN": [L - x for x in seeds["val_mae"]], "white box − LNN+FNN": [W - x for x in seeds["val_mae"]]},
        note=f"Validation MAE (N): LNN {_g(L)}, white box {_g(W)}, LNN+FNN per FNN seed {_seeds_text(seeds['val_mae'])} "
             "(on the chosen LNN, the best of its seeds: the interval covers the FNN's seeds)."))
    px, py = t1["peak_force_xy"]
    out.append(_C["table1_below_2pct"].evaluate(
        {"F_x": [x / px for x in seeds["val_mae_x"]], "F_y": [y / py for y in seeds["val_mae_y"]]},
        note=f"Peak |F_x|, |F_y| {_g(px)}, {_g(py)} N; validation MAE per FNN seed F_x {_seeds_text(seeds['val_mae_x'])}, "
             f"F_y {_seeds_text(seeds['val_mae_y'])} N."))
    # -- offline test
    out.append(_C["test_nn_below_wb"].evaluate({"LNN+FNN": test["nn_mae_seeds"], "white box": test["wb_mae"]}, note=(
        f"Offset-corrected MAE, mean of the ten sets (N): LNN+FNN per FNN seed {_seeds_text(test['nn_mae_seeds'])}, "
        f"white box {_g(test['wb_mae'])}; ratio {test['ratio']:.3g} with the chosen seed (paper 0.0505 / 0.0794 = "
        "0.64).")))
    # -- closed loop
    ps = cl["pd_nn_seeds"]
    out.append(_C["ff_cuts_error_90pct"].evaluate({"white box": cl["pd_wb"]["reduction"], "LNN+FNN": ps["reduction"]},
                                                  note=(
        f"RMS tracking error (mrad): PD alone {1e3 * cl['pd']['rms_error']:.3g}, white box "
        f"{1e3 * cl['pd_wb']['rms_error']:.3g}, LNN+FNN per FNN seed {_seeds_text(1e3 * np.asarray(ps['rms_error']))}.")))
    out.append(_C["fb_much_smaller"].evaluate(ps["fb_over_ff"], note=(
        f"Per FNN seed {_seeds_text(ps['fb_over_ff'])}; with the white-box feedforward {_g(cl['pd_wb']['fb_over_ff'])}.")))
    # -- extrapolation (beyond the paper)
    gl, gf = ex["lnn"]["growth_seeds"], ex["fnn"]["growth_seeds"]
    lo, fo = np.mean(ex["lnn"]["outer_mae_seeds"]), np.mean(ex["fnn"]["outer_mae_seeds"])
    out.append(_C["lnn_extrapolates_better"].evaluate({"LNN": gl, "plain FNN": gf}, note=(
        f"Growth per seed: LNN {_seeds_text(gl)}, FNN {_seeds_text(gf)}. Inner / outer MAE, mean over seeds: LNN "
        f"{_g(np.mean(ex['lnn']['inner_mae_seeds']))} / {_g(lo)} N, FNN {_g(np.mean(ex['fnn']['inner_mae_seeds']))} / "
        f"{_g(fo)} N; inner radius {1e3 * ex['radius_m']:.3g} mm."
        + (f" In absolute terms the LNN is worse outside: {lo / fo:.2g}× the FNN's outer error." if lo > fo else ""))))
    return out


# == tables and figures ===========================================================================
def describe_plant(plant) -> str:
    """A Markdown table of the plant's parameters (every field of its params), for the notebook."""
    from ..results import markdown_table

    rows = []
    for k, v in asdict(plant.params).items():
        rows.append((k, v if not isinstance(v, (list, tuple)) else ", ".join(f"{x:.4g}" if isinstance(x, float) else str(x)
                                                                              for x in np.ravel(v))))
    return markdown_table(("parameter", "value"), rows)


def table1_rows(t1: dict):
    header = ("model", "train MAE (N)", "validation MAE F_x (N)", "validation MAE F_y (N)", "validation MAE (N)")
    rows = [(k,) + tuple(t1[k][c] for c in ("train_mae", "val_mae_x", "val_mae_y", "val_mae"))
            for k in ("LNN", "LNN+FNN", "white box")]
    return header, rows


def study_rows(res: dict, key_label: str, test: bool = False):
    header = (key_label, "best val MAE (N)", "std over seeds (N)", "mean over seeds (N)", "train MAE (N)") + (
        ("test MAE (N)",) if test else ())
    rows = [(str(k), v["best_mae"], v["std"], v["mean"], v["train_mae"]) + ((v["test_mae"],) if test else ())
            for k, v in res.items()]
    return header, rows


def test_rows(test: dict):
    header = ("λ (s)", "LNN+FNN MAE, offset-corrected (N)", "white box MAE, offset-corrected (N)",
              "LNN+FNN offset F_x, F_y (N)", "LNN+FNN plain MAE (N)")
    rows = [(r["wavelength"], r["nn"], r["wb"], ", ".join(f"{x:.3g}" for x in r["nn_offset_xy"]), r["nn_plain"])
            for r in test["sets"]]
    rows.append(("mean", test["nn_mae"], test["wb_mae"], "", ""))
    return header, rows


def closed_loop_rows(cl: dict):
    header = ("controller", "RMS error q_1 (mrad)", "RMS error q_2 (mrad)", "reduction vs PD",
              "RMS F_ff (N)", "RMS F_fb (N)")
    rows = []
    for k, label in CONTROLLERS.items():
        c = cl[k]
        rows.append((label, 1e3 * c["rms_error_xy"][0], 1e3 * c["rms_error_xy"][1], c.get("reduction", 0.0),
                     float(np.sqrt(np.mean(np.square(c["rms_ff_xy"])))),
                     float(np.sqrt(np.mean(np.square(c["rms_fb_xy"]))))))
    return header, rows


def plot_paths(data: Data, plant):
    """The nine training paths in the plane and the inner workspace of the extrapolation test."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for d in data.train:
        xy = xy_of(d, plant)
        axes[0].plot(1e3 * xy[:, 0], 1e3 * xy[:, 1], lw=0.4, label=f"λ = {d.meta['wavelength']:g} s")
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("x (mm)")
    axes[0].set_ylabel("y (mm)")
    axes[0].legend(fontsize=6, frameon=False, ncol=2)
    axes[0].set_title("End-effector paths of the nine data sets")
    d = data.train[0]
    axes[1].plot(d.t, np.degrees(d.q), lw=0.7)
    axes[1].set_xlabel("t (s)")
    axes[1].set_ylabel("q (deg)")
    axes[1].set_title(f"Actuator angles, data set 1 (λ = {d.meta['wavelength']:g} s)")
    fig.tight_layout()
    return fig


PLOT_EVERY = 2  # Fig. 3 draws every 2nd of its samples (see plot_fig3)


def plot_fig3(data: Data, wb: WhiteBox, plant, P: Params):
    """Fig. 3: q, q̇, q̈, F and the white-box misfit ΔF over the concatenated data sets."""
    import matplotlib.pyplot as plt

    d = data.all
    idx = subsample(len(d), P.wb_samples)
    dF = d.tau[idx] - wb_force(wb, plant, d, idx)
    x = np.arange(len(idx))
    # every PLOT_EVERY-th white-box sample is drawn: with 7,200 samples that is still more points a
    # line than the figure has pixel columns (10 in at 150 dpi), and it keeps the PDF small
    k = slice(None, None, PLOT_EVERY)
    fig, axes = plt.subplots(5, 1, figsize=(10, 9), sharex=True)
    for ax, y, lab in zip(axes, (d.q[idx], d.qd[idx], d.qdd[idx], d.tau[idx], dF),
                          ("q (rad)", "q̇ (rad/s)", "q̈ (rad/s²)", "F (N)", "ΔF (N)")):
        ax.plot(x[k], y[k, 0], lw=0.5, label="x")
        ax.plot(x[k], y[k, 1], lw=0.5, label="y")
        ax.set_ylabel(lab)
    bounds = np.nonzero(np.diff(d.extras["set"][idx]))[0]
    for ax in axes:
        for b in bounds:
            ax.axvline(b, color="k", lw=0.4, alpha=0.4)
    axes[0].legend(frameon=False, fontsize=8, ncol=2)
    axes[-1].set_xlabel("sample (white-box samples of the nine data sets, concatenated)")
    fig.suptitle(f"Fig. 3: data and white-box misfit with r = {wb.rank} parameter combinations")
    fig.tight_layout()
    return fig


def plot_svd(wbm: dict):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    s = np.asarray(wbm["singular_values"])
    axes[0].semilogy(np.arange(1, len(s) + 1), s, "o-")
    axes[0].set_xlabel("index")
    axes[0].set_ylabel("σ_i / σ_1 (columns scaled)")
    axes[0].set_title("Singular values of Φ (17 columns)")
    r = np.arange(1, len(wbm["residual_rms"]) + 1)
    axes[1].plot(r, wbm["residual_rms"], "o-")
    axes[1].axvline(wbm["rank"], color="C1", ls="--", label=f"r* = {wbm['rank']}")
    axes[1].axvline(12, color="k", ls=":", label="paper: 12")
    axes[1].set_xlabel("parameter combinations r")
    axes[1].set_ylabel("residual RMS (N)")
    axes[1].set_yscale("log")
    axes[1].legend(frameon=False)
    axes[1].set_title("Residual against r")
    fig.tight_layout()
    return fig


def plot_studies(lnn: dict, fnn: dict):
    """The side studies: LNN activation, size and samples; FNN activation and size (train/val/test)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 7))
    for ax, res, title in ((axes[0, 0], lnn["activation"], "LNN activation (best ± std over seeds)"),
                           (axes[1, 0], fnn["activation"], "FNN activation")):
        keys = list(res)
        ax.bar(keys, [res[k]["best_mae"] for k in keys], yerr=[res[k]["std"] for k in keys], capsize=4)
        ax.set_ylabel("validation MAE (N)")
        ax.set_title(title, fontsize=9)
    keys = list(lnn["size"])
    axes[0, 1].bar(keys, [lnn["size"][k]["best_mae"] for k in keys], yerr=[lnn["size"][k]["std"] for k in keys],
                   capsize=3)
    axes[0, 1].set_title("LNN size (layers x neurons)", fontsize=9)
    axes[0, 1].tick_params(axis="x", rotation=60, labelsize=7)
    n = sorted(lnn["samples"])
    axes[0, 2].errorbar([lnn["samples_train"][k] for k in n], [lnn["samples"][k]["best_mae"] for k in n],
                        yerr=[lnn["samples"][k]["std"] for k in n], marker="o", capsize=3)
    axes[0, 2].axvline(14000, color="k", ls=":", label="paper: 14,000")
    axes[0, 2].set_xscale("log")
    axes[0, 2].set_xlabel("training samples")
    axes[0, 2].set_title("LNN: MAE against samples", fontsize=9)
    axes[0, 2].legend(frameon=False)
    keys = list(fnn["size"])
    x = np.arange(len(keys))
    for k, (part, lab) in enumerate((("train_mae", "train"), ("best_mae", "validation"), ("test_mae", "test"))):
        axes[1, 1].bar(x + (k - 1) * 0.27, [fnn["size"][c][part] for c in keys], 0.27, label=lab)
    axes[1, 1].set_xticks(x, keys, rotation=60, fontsize=7)
    axes[1, 1].legend(frameon=False, fontsize=8)
    axes[1, 1].set_title("FNN size: train / validation / test MAE", fontsize=9)
    n = sorted(fnn["samples"])
    for part, lab in (("train_mae", "train"), ("best_mae", "validation"), ("test_mae", "test")):
        axes[1, 2].plot(n, [fnn["samples"][k][part] for k in n], "o-", label=lab)
    axes[1, 2].set_xscale("log")
    axes[1, 2].set_xlabel("samples (before the 70/30 split)")
    axes[1, 2].set_title("Fig. 4: FNN MAE against samples", fontsize=9)
    axes[1, 2].legend(frameon=False)
    for ax in axes.ravel():
        ax.set_ylabel("MAE (N)")
    fig.tight_layout()
    return fig


def plot_fig5(data: Data, combined: Combined):
    """Fig. 5: estimated (LNN+FNN) and measured forces on the λ = 7.0 and 0.5 test trajectories."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 5.5), sharex="col")
    for j, lam in enumerate(FIG5_WAVELENGTHS):
        ds = next(d for d in data.test if abs(d.meta["wavelength"] - lam) < 1e-9)
        Fh = combined.predict(ds)
        for c, name in enumerate(("F_x", "F_y")):
            ax = axes[c, j]
            ax.plot(ds.t, ds.tau[:, c], lw=0.8, label="measured")
            ax.plot(ds.t, Fh[:, c], lw=0.8, ls="--", label="LNN+FNN")
            ax.set_ylabel(f"{name} (N)")
            if c == 0:
                ax.set_title(f"test trajectory λ = {lam:g} s")
        axes[1, j].set_xlabel("t (s)")
    axes[0, 0].legend(frameon=False, fontsize=8)
    fig.suptitle("Fig. 5: estimated vs measured actuator forces")
    fig.tight_layout()
    return fig


def plot_fig6_fig7(cl: dict):
    """Fig. 6 (FF vs FB with the LNN+FNN feedforward) and Fig. 7 (tracking error of each controller)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 6), sharex=True)
    tr = cl["pd_nn"]["trace"]
    for c in range(2):
        axes[c, 0].plot(tr["t"], tr["F_ff"][:, c], lw=0.8, label="FF (LNN+FNN)")
        axes[c, 0].plot(tr["t"], tr["F_fb"][:, c], lw=0.8, label="FB (PD)")
        axes[c, 0].set_ylabel(f"F_{'xy'[c]} (N)")
        for k, label in CONTROLLERS.items():
            t = cl[k]["trace"]
            axes[c, 1].plot(t["t"], 1e3 * (t["q"][:, c] - t["q_ref"][:, c]), lw=0.7, label=label)
        axes[c, 1].set_ylabel(f"q_{c + 1} − q_ref (mrad)")
    axes[0, 0].legend(frameon=False, fontsize=8)
    axes[0, 1].legend(frameon=False, fontsize=8)
    axes[0, 0].set_title("Fig. 6: feedforward and feedback forces")
    axes[0, 1].set_title("Fig. 7: tracking error, λ = 4.0 reference")
    for ax in axes[1]:
        ax.set_xlabel("t (s)")
    fig.tight_layout()
    return fig


def plot_extrapolation(data: Data, ex: dict, lnn: dict, plant, P: Params):
    import matplotlib.pyplot as plt

    t = data.test_all
    xy = xy_of(t, plant)
    r = np.linalg.norm(xy, axis=1)
    X = features(t)
    bins = np.linspace(0, r.max() * 1.0001, 13)
    mid = (bins[1:] + bins[:-1]) / 2
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for name, label in (("lnn", "LNN"), ("fnn", "plain FNN (same size)")):
        e = np.abs(t.tau - lnn["extrap"][name]["model"].predict(X)).mean(axis=1)
        vals = [e[(r >= a) & (r < b)].mean() if np.any((r >= a) & (r < b)) else np.nan
                for a, b in zip(bins[:-1], bins[1:])]
        ax.plot(1e3 * mid, vals, "o-", label=f"{label}: growth {ex[name]['growth']:.2f}×")
    ax.axvline(1e3 * ex["radius_m"], color="k", ls=":", label="edge of the training region")
    ax.set_yscale("log")
    ax.set_xlabel("end-effector distance from the centre (mm)")
    ax.set_ylabel("MAE on the test trajectories (N)")
    ax.set_title("Extrapolation: trained inside the circle only")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    return fig


WALL_CLOCK = ("train_s",)  # wall-clock entries of a result: timings, never metrics


def numbers(obj):
    """The numeric part of a result (for ``run.metrics``: numbers a rerun reproduces): dicts and
    lists of numbers kept; models, subsets, traces, labels, wall-clock times (``WALL_CLOCK``, see
    :func:`train_times`) and arrays longer than 64 dropped; int keys become strings."""
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if k in ("model", "fit", "subset", "trace", "label") + WALL_CLOCK:
                continue
            v = numbers(v)
            if v is not None:
                out[str(k)] = v
        return out
    if isinstance(obj, np.ndarray):
        obj = obj.tolist() if obj.size <= 64 else None
    if isinstance(obj, (list, tuple)):
        vals = [numbers(v) for v in obj]
        return vals if vals and all(v is not None for v in vals) else None
    if isinstance(obj, bool) or obj is None:
        return None
    if isinstance(obj, (int, float, np.integer, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    return None


def train_times(results: dict) -> dict:
    """{job: seconds} of a stage's results (``lnn_stage`` / ``fnn_stage``), for ``run.timings``."""
    out = {}
    for k, v in results.items():
        if isinstance(v, dict) and "train_s" in v:
            out[str(k)] = float(v["train_s"])
        elif isinstance(v, dict):
            out.update({f"{k}/{kk}": t for kk, t in train_times(v).items()})
    return out


def make_plant():
    """The study's plant: ``FlexurePlant()`` with its module's default (documented) parameters."""
    return _plant()


def unmodelled_effects(plant) -> str:
    """Markdown list of what the plant has and the white-box model leaves out, with the sizes read
    from the plant's parameters (``FlexureParams``)."""
    p = plant.params
    if not getattr(p, "unmodelled", True):
        return "- none: this plant runs with `unmodelled=False` (rigid model only)."
    lf_ = p.flexure_length
    return "\n".join([
        f"- **flexure pivot shift**: each cross-flexure's centre moves c·L_f·φ² along its link, c = {p.pivot_shift:g}, "
        f"L_f = {1e3 * lf_:g} mm ({1e3 * p.pivot_shift * lf_ * 0.25 ** 2:.2g} mm at φ = 0.25 rad); the white box "
        "assumes ideal pivots;",
        f"- **cable forces**: a flat cable to each actuator pulls with T = T0 + k_c·(ℓ − ℓ0), T0 = {p.cable_tension:g} N, "
        f"k_c = {p.cable_stiffness:g} N/m, ℓ0 = {1e3 * p.cable_length:g} mm, at {np.degrees(p.cable_angle):.0f}° to the "
        "lever's motion: a position-dependent force no quadratic spring in q represents;",
        f"- **cogging**: F_cog = −A·sin(2π·Y/p + φ₀) on each actuator, A = {p.cogging_amplitude:g} N, pitch "
        f"p = {1e3 * p.cogging_pitch:g} mm, φ₀ = {', '.join(f'{x:g}' for x in p.cogging_phase)} rad;",
        f"- **cable friction**: the cables' bending hysteresis as a smooth Coulomb force −F_c·tanh(Ẏ/v_s) on each "
        f"actuator, F_c = {p.cable_friction:g} N, v_s = {1e3 * p.cable_friction_speed:g} mm/s;",
        f"- **force constant over the stroke**: the actuators' force falls as (1 − ε·(Y/Y_s)²), ε = "
        f"{p.force_constant_drop:g} at Y_s = {1e3 * p.force_constant_stroke:g} mm (the white box assumes a constant "
        "force-to-current ratio);",
        f"- **force offsets** (modelled by the white box's 2×2 offset columns, not by the networks' inputs): "
        f"sets 1-7 {tuple(p.force_offsets[0])} N, sets 8-9 {tuple(p.force_offsets[1])} N;",
        f"- **sensing**: encoders quantised to {1e6 * p.encoder_resolution:g} µm on Y (lever r = {1e3 * p.lever:g} mm), "
        f"the PD's velocity an encoder difference through a {p.velocity_cutoff_hz:g} Hz low-pass; PD gains "
        f"kp = {p.kp:g} N/m, kd = {p.kd:g} N·s/m on Y.",
    ])
