import numpy as np
import pytest
from scipy import signal

from studylib.signals import (
    differentiate,
    downsample,
    downsample_time,
    fft_lowpass,
    lowpass,
    moving_average,
    second_derivative,
)

FS = 1000.0
T = np.arange(0, 10, 1 / FS)
INNER = slice(1000, -1000)  # away from the filter's edge transients


def tone(f, t=T):
    return np.sin(2 * np.pi * f * t)


# ---------------------------------------------------------------- lowpass


def test_lowpass_pass_band_keeps_amplitude_and_phase():
    fc = 10.0
    x = tone(0.1 * fc)
    y = lowpass(x, fc, FS)
    assert np.max(np.abs(y[INNER])) == pytest.approx(1.0, abs=0.01)
    # zero phase: the output lies on top of the input (no lag)
    np.testing.assert_allclose(y[INNER], x[INNER], atol=0.01)
    # a causal filter of the same design would lag visibly
    causal = signal.sosfilt(signal.butter(4, fc, output="sos", fs=FS), x)
    assert np.max(np.abs(causal[INNER] - x[INNER])) > 0.05


def test_lowpass_stop_band_attenuates():
    fc = 10.0
    y = lowpass(tone(10 * fc), fc, FS)
    assert np.max(np.abs(y[INNER])) < 0.01


def test_lowpass_channels_independent():
    fc = 10.0
    x = np.column_stack([tone(1.0), tone(100.0)])
    y = lowpass(x, fc, FS)
    assert y.shape == x.shape
    np.testing.assert_allclose(y[INNER, 0], x[INNER, 0], atol=0.01)
    assert np.max(np.abs(y[INNER, 1])) < 0.01


def test_lowpass_bad_cutoff():
    with pytest.raises(ValueError, match="cutoff_hz"):
        lowpass(T, 500.0, FS)
    with pytest.raises(ValueError, match="cutoff_hz"):
        lowpass(T, 0.0, FS)
    with pytest.raises(ValueError, match="fs"):
        lowpass(T, 10.0, -1.0)
    with pytest.raises(ValueError, match="order"):
        lowpass(T, 10.0, FS, order=0)


# ---------------------------------------------------------------- differentiate


def test_differentiate_sine_to_cosine():
    f, dt = 1.0, 1 / FS
    w = 2 * np.pi * f
    x = np.column_stack([np.sin(w * T), 3 * np.sin(w * T)])
    v = differentiate(x, dt)
    assert v.shape == x.shape
    expected = w * np.cos(w * T)
    # central differences: error ~ w^3 dt^2 / 6 ~ 4e-5
    np.testing.assert_allclose(v[1:-1, 0], expected[1:-1], atol=1e-4)
    np.testing.assert_allclose(v[1:-1, 1], 3 * expected[1:-1], atol=3e-4)
    # second-order one-sided at the ends too
    np.testing.assert_allclose(v[[0, -1], 0], expected[[0, -1]], atol=3e-4)


def test_second_derivative_sine():
    w, dt = 2 * np.pi, 1 / FS
    a = second_derivative(np.sin(w * T), dt)
    np.testing.assert_allclose(a[2:-2], -(w**2) * np.sin(w * T[2:-2]), atol=1e-3)
    np.testing.assert_array_equal(a, differentiate(np.sin(w * T), dt, n=2))


def test_differentiate_filter_helps_with_noise():
    w, dt = 2 * np.pi, 1 / FS
    rng = np.random.default_rng(0)
    x = np.sin(w * T) + 1e-3 * rng.standard_normal(T.size)
    expected = w * np.cos(w * T)
    raw = differentiate(x, dt)
    filtered = differentiate(x, dt, cutoff_hz=5.0)
    err_raw = np.sqrt(np.mean((raw[INNER] - expected[INNER]) ** 2))
    err_filt = np.sqrt(np.mean((filtered[INNER] - expected[INNER]) ** 2))
    assert err_raw > 0.5  # white noise / dt blows up
    assert err_filt < 0.02
    assert err_filt < err_raw / 30


def test_differentiate_bad_inputs():
    with pytest.raises(ValueError, match="dt"):
        differentiate(T, 0.0)
    with pytest.raises(ValueError, match="3 samples"):
        differentiate([1.0, 2.0], 0.1)
    with pytest.raises(ValueError, match="n must"):
        differentiate(T, 0.1, n=0)


# ---------------------------------------------------------------- fft_lowpass


def test_fft_lowpass_exact_on_bin_tones():
    fs, n = 100.0, 1000  # bins every 0.1 Hz
    t = np.arange(n) / fs
    keep = 0.7 * np.sin(2 * np.pi * 5.0 * t)
    drop = 0.3 * np.cos(2 * np.pi * 20.0 * t)
    y = fft_lowpass(keep + drop + 2.0, 10.0, fs)
    assert y.shape == (n,)
    np.testing.assert_allclose(y, keep + 2.0, atol=1e-12)


def test_fft_lowpass_odd_length_and_channels():
    fs, n = 50.0, 501
    t = np.arange(n) / fs
    f_lo, f_hi = 10 * fs / n, 200 * fs / n  # exactly on bins
    x = np.column_stack([np.sin(2 * np.pi * f_lo * t), np.sin(2 * np.pi * f_hi * t)])
    y = fft_lowpass(x, 5.0, fs)
    assert y.shape == x.shape
    np.testing.assert_allclose(y[:, 0], x[:, 0], atol=1e-12)
    np.testing.assert_allclose(y[:, 1], 0.0, atol=1e-12)


# ---------------------------------------------------------------- moving_average


def test_moving_average_hand_values():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    np.testing.assert_allclose(moving_average(x, 3), [4 / 3, 2.0, 3.0, 4.0, 14 / 3])
    # even window: sample i averages i-1 and i
    np.testing.assert_allclose(moving_average(x, 2), [1.0, 1.5, 2.5, 3.5, 4.5])
    np.testing.assert_allclose(moving_average(x, 1), x)


def test_moving_average_columns_and_constant():
    x = np.column_stack([np.full(7, 2.5), np.arange(7)])
    y = moving_average(x, 5)
    np.testing.assert_allclose(y[:, 0], 2.5)
    np.testing.assert_allclose(y[:, 1], [0.6, 1.2, 2.0, 3.0, 4.0, 4.8, 5.4])
    # integer input must not be truncated to integer averages
    np.testing.assert_allclose(moving_average(np.arange(7), 5), y[:, 1])
    with pytest.raises(ValueError, match="window"):
        moving_average(x, 0)
    with pytest.raises(ValueError, match="window"):
        moving_average(x, 2.0)


# ---------------------------------------------------------------- downsample


@pytest.mark.parametrize("n", [1000, 1001, 1003])
def test_downsample_lengths_match_time(n):
    x = np.random.default_rng(1).standard_normal((n, 2))
    t = np.arange(n) / FS
    for antialias in (True, False):
        y = downsample(x, 4, antialias=antialias)
        assert y.shape == (-(-n // 4), 2)
        assert len(downsample_time(t, 4)) == y.shape[0]
    np.testing.assert_array_equal(downsample(x, 4, antialias=False), x[::4])


def test_downsample_preserves_low_tone_and_rejects_alias():
    low = tone(2.0)
    y = downsample(low, 10)  # new rate 100 Hz, Nyquist 50 Hz
    t_new = downsample_time(T, 10)
    # decimate's Chebyshev I has 0.05 dB ripple per pass (~1.2 % after two passes);
    # a one-sample lag would give errors of ~0.13
    np.testing.assert_allclose(y[100:-100], tone(2.0, t_new)[100:-100], atol=0.015)
    # 95 Hz aliases to 5 Hz at 100 Hz: plain slicing keeps it, antialias removes it
    high = tone(95.0)
    assert np.max(np.abs(downsample(high, 10, antialias=False))) > 0.9
    assert np.max(np.abs(downsample(high, 10)[100:-100])) < 0.01


def test_downsample_bad_factor():
    with pytest.raises(ValueError, match="factor"):
        downsample(T, 0)
    with pytest.raises(ValueError, match="factor"):
        downsample_time(T, 1.5)
