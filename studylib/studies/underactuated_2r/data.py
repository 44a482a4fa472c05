"""Study 03's data (section 3, Figs. 3 and 6): the square-wave runs of the arm (training and an
unseen excitation), the 75 sets, the network's inputs (time, or recent history) and the scaling."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ...cache import Cache
from ...dataset import Dataset
from ...params import ParameterError, StudyParams
from ...plants.arm2r import Arm2RParams, Arm2RPlant, square_command


NAME = "03_underactuated_2r"
PAPER_ERROR_PCT = 4.9          # the paper's average absolute error after 100,000 iterations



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


def command(P: StudyParams, plant: Arm2RPlant, test: bool = False) -> np.ndarray:
    """The square-wave command (V), one value a simulation step, of the training or unseen run."""
    t = np.arange(n_steps(P, plant.params)) * plant.params.dt
    return (square_command(t, P.test_amplitude, P.test_period) if test
            else square_command(t, P.amplitude, P.period))


def make_run(P: StudyParams, plant: Arm2RPlant | None = None, test: bool = False) -> Dataset:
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
