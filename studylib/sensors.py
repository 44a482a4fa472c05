"""What a sensor does to a true signal: offset, drift, noise, saturation and quantisation.

A plant computes the true signal (a joint angle, a motor current, a force); its measurement path
passes it through a :class:`Sensor` to get what the rig would have logged. The simulated state
itself is never touched. Every effect is off by default, so ``Sensor()`` measures ideally and
returns the signal unchanged (bit for bit).

Signals follow :mod:`studylib.signals`: time along axis 0, ``(N,)`` or ``(N, channels)`` for one
run, sampled at ``fs`` Hz. Each parameter is a number or one value a channel (broadcast over the
last axis). The effects, in the order a real measurement chain applies them:

1. ``offset`` (a fixed bias) plus ``offset_std`` (a constant drawn afresh for each run, as a
   force/torque sensor re-zeroed before each run, or cables that settle differently);
2. ``drift_std``: a linear drift over the run, its slope (units per second) drawn for each run;
3. ``noise_std``: zero-mean Gaussian noise of that standard deviation, white up to the Nyquist
   frequency, or limited to ``noise_band`` Hz (white noise through a 4th-order Butterworth
   low-pass, rescaled so its standard deviation is still ``noise_std``);
4. ``saturation``: the reading clipped to ``[-saturation, +saturation]`` (the sensor's range);
5. ``resolution``: rounded to a multiple of the step (an encoder count, an ADC's least
   significant bit).

Random draws come from the ``numpy.random.Generator`` passed in, so a seeded stream gives the same
measurement every time. :func:`noise_std_from_density` turns a datasheet's noise density
(units/√Hz) into a standard deviation over a band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["Sensor", "noise_std_from_density", "quantise"]


def _values(name: str, value, *, allow_none: bool = False, positive: bool = False, signed: bool = False):
    """``value`` as a float array (a number, or one a channel), else ValueError naming the field."""
    if value is None:
        if allow_none:
            return None
        raise ValueError(f"Sensor.{name} must be a number or one number a channel, got None")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"Sensor.{name} must be a number or one number a channel, got {value!r}") from None
    if a.ndim > 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise ValueError(f"Sensor.{name} must be a finite number or a 1-D array of them, got {value!r}")
    if not signed and np.any(a <= 0 if positive else a < 0):
        raise ValueError(f"Sensor.{name} must be {'> 0' if positive else '>= 0'}, got {value!r}")
    return a


def quantise(x, step) -> np.ndarray:
    """``x`` rounded to the nearest multiple of ``step`` (per channel; a step of 0 leaves it)."""
    x = np.asarray(x, dtype=float)
    step = np.asarray(step, dtype=float)
    safe = np.where(step > 0, step, 1.0)
    return np.where(step > 0, np.round(x / safe) * safe, x)


def noise_std_from_density(density, band_hz) -> np.ndarray | float:
    """Standard deviation of white noise of ``density`` (units/√Hz) over ``band_hz`` Hz."""
    d, b = np.asarray(density, dtype=float), np.asarray(band_hz, dtype=float)
    if np.any(d < 0) or np.any(b <= 0):
        raise ValueError(f"density must be >= 0 and band > 0, got {density!r}, {band_hz!r}")
    out = d * np.sqrt(b)
    return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class Sensor:
    """One sensor (or one kind of sensor on several channels); see the module's doc for the
    effects and their order. ``source`` says where the values come from (the paper's section, a
    datasheet); it is part of the parameters a plant's data are keyed on."""

    noise_std: float | tuple = 0.0
    noise_band: float | None = None      # Hz; None: white up to fs / 2
    resolution: float | tuple = 0.0      # quantisation step; 0: none
    offset: float | tuple = 0.0          # fixed bias
    offset_std: float | tuple = 0.0      # a constant per run, drawn N(0, offset_std²)
    drift_std: float | tuple = 0.0       # per run a slope (units/s), drawn N(0, drift_std²)
    saturation: float | tuple | None = None  # |reading| at most this
    source: str = ""

    def __post_init__(self):
        for name in ("noise_std", "resolution", "offset_std", "drift_std"):
            _values(name, getattr(self, name))
        _values("offset", self.offset, signed=True)
        _values("noise_band", self.noise_band, allow_none=True, positive=True)
        _values("saturation", self.saturation, allow_none=True, positive=True)
        if self.noise_band is not None and np.ndim(self.noise_band):
            raise ValueError("Sensor.noise_band must be one number (the band of every channel)")

    @property
    def ideal(self) -> bool:
        """True when every effect is off (the measurement is the true signal)."""
        zero = all(not np.any(np.asarray(getattr(self, k), dtype=float))
                   for k in ("noise_std", "resolution", "offset", "offset_std", "drift_std"))
        return zero and self.saturation is None

    def measure(self, x, fs: float, rng: np.random.Generator | None = None) -> np.ndarray:
        """The reading of one run of the true signal ``x`` ((N,) or (N, channels), at ``fs`` Hz).

        ``rng`` is needed as soon as an effect draws (offset_std, drift_std, noise_std); an ideal
        sensor returns ``x`` as a float array, unchanged."""
        x = np.asarray(x, dtype=float)
        if x.ndim not in (1, 2) or len(x) == 0:
            raise ValueError(f"x must be a non-empty (N,) or (N, channels) array, got shape {x.shape}")
        fs = float(fs)
        if not (np.isfinite(fs) and fs > 0):
            raise ValueError(f"fs must be a positive finite sample rate in Hz, got {fs}")
        if self.ideal:
            return x.copy()
        channels = x.shape[1:]  # () or (c,)
        draws = any(np.any(np.asarray(getattr(self, k), dtype=float)) for k in ("noise_std", "offset_std", "drift_std"))
        if draws and rng is None:
            raise ValueError("this sensor draws offsets, drift or noise: pass rng (a numpy Generator)")
        y = x + np.asarray(self.offset, dtype=float)
        if np.any(np.asarray(self.offset_std, dtype=float)):
            y = y + rng.standard_normal(channels) * np.asarray(self.offset_std, dtype=float)
        if np.any(np.asarray(self.drift_std, dtype=float)):
            slope = rng.standard_normal(channels) * np.asarray(self.drift_std, dtype=float)
            t = np.arange(len(x)) / fs
            y = y + (t[:, None] if x.ndim == 2 else t) * slope
        if np.any(np.asarray(self.noise_std, dtype=float)):
            y = y + self._noise(x.shape, fs, rng)
        if self.saturation is not None:
            s = np.asarray(self.saturation, dtype=float)
            y = np.clip(y, -s, s)
        if np.any(np.asarray(self.resolution, dtype=float)):
            y = quantise(y, self.resolution)
        return y

    def measure_runs(self, runs, fs: float, rng: np.random.Generator | None = None) -> np.ndarray:
        """:meth:`measure` of each run of ``runs`` ((R, N) or (R, N, channels)), in order, each with
        its own offset, drift and noise from ``rng``."""
        runs = np.asarray(runs, dtype=float)
        if runs.ndim not in (2, 3):
            raise ValueError(f"runs must be (R, N) or (R, N, channels), got shape {runs.shape}")
        return np.stack([self.measure(r, fs, rng) for r in runs])

    def _noise(self, shape, fs: float, rng: np.random.Generator) -> np.ndarray:
        std = np.asarray(self.noise_std, dtype=float)
        if self.noise_band is None:
            return rng.standard_normal(shape) * std
        band = float(self.noise_band)
        if not band < fs / 2:
            raise ValueError(f"noise_band {band} Hz must be below the Nyquist frequency {fs / 2} Hz")
        sos = signal.butter(4, band, fs=fs, output="sos")
        # the filter's noise gain, the root sum of squares of its impulse response; the first
        # samples (the filter settling from rest) are drawn and dropped
        settle = int(np.ceil(20 * fs / band))
        impulse = np.zeros(max(settle, 64))
        impulse[0] = 1.0
        gain = np.sqrt(np.sum(signal.sosfilt(sos, impulse) ** 2))
        white = rng.standard_normal((shape[0] + settle,) + tuple(shape[1:]))
        return signal.sosfilt(sos, white, axis=0)[settle:] / gain * std
