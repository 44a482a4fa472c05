"""Filtering, differentiation and downsampling of sampled signals.

Every function works along axis 0 (time) and accepts ``(N,)`` or
``(N, channels)`` arrays; frequencies are in Hz and time steps in seconds.
"""

from __future__ import annotations

import numbers

import numpy as np
from scipy import fft, ndimage, signal

__all__ = [
    "lowpass",
    "differentiate",
    "second_derivative",
    "fft_lowpass",
    "moving_average",
    "downsample",
    "downsample_time",
]


def _as_signal(x, name: str = "x") -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim not in (1, 2) or x.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty (N,) or (N, channels) array, got shape {x.shape}")
    return x


def _positive(name: str, value) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive finite number, got {value}")
    return value


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
        raise ValueError(f"{name} must be a positive int, got {value!r}")
    return int(value)


def lowpass(x, cutoff_hz, fs, order=4) -> np.ndarray:
    """Zero-phase Butterworth low-pass filter along axis 0.

    A Butterworth design of the given ``order`` (second-order sections) run
    forwards and backwards (``scipy.signal.sosfiltfilt``), so there is no
    phase lag and the effective magnitude response is the design's squared.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, channels)
        Signal sampled at ``fs``.
    cutoff_hz : float
        -3 dB frequency of the single-pass design [Hz], ``0 < cutoff_hz < fs/2``.
    fs : float
        Sampling rate [Hz].
    order : int, default 4
        Butterworth order.

    Returns
    -------
    ndarray, same shape as ``x``
    """
    x = _as_signal(x)
    fs = _positive("fs", fs)
    cutoff_hz = float(cutoff_hz)
    if not 0 < cutoff_hz < fs / 2:
        raise ValueError(f"cutoff_hz must satisfy 0 < cutoff_hz < fs/2 = {fs / 2}, got {cutoff_hz}")
    order = _positive_int("order", order)
    sos = signal.butter(order, cutoff_hz, btype="low", output="sos", fs=fs)
    return signal.sosfiltfilt(sos, x, axis=0)


def differentiate(x, dt, cutoff_hz=None, order=4, n=1) -> np.ndarray:
    """Numerical time derivative along axis 0, optionally low-pass filtered first.

    If ``cutoff_hz`` is given the signal is first filtered with
    :func:`lowpass` (zero phase, Butterworth of ``order``) and then
    differentiated.  Differentiation uses ``np.gradient`` with second-order
    accurate central differences inside and one-sided second-order differences
    at the ends; for ``n = 2`` it is applied twice.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, channels)
        Signal sampled every ``dt``; N >= 3.
    dt : float
        Sample period [s].
    cutoff_hz : float, optional
        Low-pass cutoff [Hz] applied before differentiating; None for none.
    order : int, default 4
        Butterworth order of the pre-filter.
    n : int, default 1
        Order of the derivative (1 = velocity from position, 2 = acceleration).

    Returns
    -------
    ndarray, same shape as ``x``
        The n-th derivative, in units of x per second**n.
    """
    x = _as_signal(x)
    dt = _positive("dt", dt)
    n = _positive_int("n", n)
    if x.shape[0] < 3:
        raise ValueError(f"x needs at least 3 samples along axis 0, got {x.shape[0]}")
    if cutoff_hz is not None:
        x = lowpass(x, cutoff_hz, 1.0 / dt, order=order)
    for _ in range(n):
        x = np.gradient(x, dt, axis=0, edge_order=2)
    return x


def second_derivative(x, dt, cutoff_hz=None, order=4) -> np.ndarray:
    """Second time derivative; same as ``differentiate(x, dt, cutoff_hz, order, n=2)``."""
    return differentiate(x, dt, cutoff_hz=cutoff_hz, order=order, n=2)


def fft_lowpass(x, cutoff_hz, fs) -> np.ndarray:
    """Ideal (brick-wall) low-pass: zero every rFFT bin above ``cutoff_hz``.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, channels)
        Signal sampled at ``fs``.
    cutoff_hz : float
        Highest frequency kept [Hz]; bins at exactly ``cutoff_hz`` are kept.
    fs : float
        Sampling rate [Hz].

    Returns
    -------
    ndarray, same shape as ``x``
    """
    x = _as_signal(x)
    fs = _positive("fs", fs)
    cutoff_hz = _positive("cutoff_hz", cutoff_hz)
    n_samples = x.shape[0]
    spectrum = fft.rfft(x, axis=0)
    freqs = fft.rfftfreq(n_samples, d=1.0 / fs)
    spectrum[freqs > cutoff_hz] = 0
    return fft.irfft(spectrum, n=n_samples, axis=0)


def moving_average(x, window) -> np.ndarray:
    """Centred moving average along axis 0, same length as ``x``.

    Uses ``scipy.ndimage.uniform_filter1d`` with ``mode='nearest'`` (the
    end samples are repeated).  For an even ``window`` the average at sample
    ``i`` covers ``i - window//2 .. i + window//2 - 1``.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, channels)
    window : int
        Number of samples averaged, >= 1.

    Returns
    -------
    ndarray, same shape as ``x``
    """
    x = _as_signal(x)
    window = _positive_int("window", window)
    return ndimage.uniform_filter1d(x, size=window, axis=0, mode="nearest")


def downsample(x, factor, antialias=True) -> np.ndarray:
    """Keep every ``factor``-th sample along axis 0.

    With ``antialias`` the signal first goes through
    ``scipy.signal.decimate(..., zero_phase=True)`` (order-8 Chebyshev type I
    at 0.8 of the new Nyquist, run forwards and backwards); otherwise plain
    ``x[::factor]``.  Both give ``ceil(N / factor)`` samples, matching
    :func:`downsample_time`.

    Parameters
    ----------
    x : array_like, shape (N,) or (N, channels)
    factor : int
        Downsampling factor, >= 1.
    antialias : bool, default True

    Returns
    -------
    ndarray, shape (ceil(N / factor),) or (ceil(N / factor), channels)
    """
    x = _as_signal(x)
    factor = _positive_int("factor", factor)
    if factor == 1:
        return x.copy()
    if not antialias:
        return x[::factor].copy()
    return signal.decimate(x, factor, axis=0, zero_phase=True)


def downsample_time(t, factor) -> np.ndarray:
    """Time vector matching :func:`downsample`: ``t[::factor]``.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s].
    factor : int
        Downsampling factor, >= 1.

    Returns
    -------
    ndarray, shape (ceil(N / factor),)
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1:
        raise ValueError(f"t must be a 1-D array, got shape {t.shape}")
    factor = _positive_int("factor", factor)
    return t[::factor].copy()
