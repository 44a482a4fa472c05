"""The shared sensor model (issue 16): each effect's statistics on signals where the answer is
known, the order of the chain, per-run draws, determinism, and an ideal sensor that changes nothing."""

import numpy as np
import pytest
from scipy import signal

from studylib.sensors import Sensor, noise_std_from_density, quantise

FS = 1000.0


def _true(n=20_000, c=2):
    t = np.arange(n) / FS
    return np.c_[np.sin(2 * np.pi * 0.5 * t), 0.3 * np.cos(2 * np.pi * 1.5 * t)][:, :c]


def test_an_ideal_sensor_returns_the_signal_bit_for_bit():
    x = _true()
    assert Sensor().ideal
    y = Sensor(source="ideal").measure(x, FS)  # no rng needed: nothing is drawn
    assert np.array_equal(y, x) and y is not x


def test_white_noise_has_the_stated_std_and_a_flat_spectrum():
    x = np.zeros((200_000, 2))
    e = Sensor(noise_std=(0.02, 0.5)).measure(x, FS, np.random.default_rng(0))
    assert e.std(axis=0) == pytest.approx([0.02, 0.5], rel=0.01)
    f, p = signal.welch(e[:, 1], fs=FS, nperseg=2048)
    low, high = p[(f > 10) & (f < 100)].mean(), p[(f > 300) & (f < 450)].mean()
    assert high / low == pytest.approx(1.0, abs=0.1)


def test_band_limited_noise_keeps_its_std_and_its_power_inside_the_band():
    x = np.zeros(400_000)
    e = Sensor(noise_std=0.1, noise_band=30.0).measure(x, FS, np.random.default_rng(1))
    assert e.std() == pytest.approx(0.1, rel=0.02)
    assert abs(e[:2000].std() / e.std() - 1) < 0.15  # no quiet start: the filter has settled
    f, p = signal.welch(e, fs=FS, nperseg=4096)
    share_above = p[f > 60].sum() / p.sum()  # a 4th-order low-pass: about 1/16 the power an octave up
    assert share_above < 0.01


def test_quantisation_rounds_to_the_step_with_the_uniform_error_of_a_step():
    step = 2 * np.pi / 4096  # a 12-bit encoder
    x = np.linspace(-1, 1, 100_001)
    y = Sensor(resolution=step).measure(x, FS)
    assert np.allclose(y / step, np.round(y / step), atol=1e-9)
    err = y - x
    assert np.abs(err).max() <= step / 2 + 1e-12
    assert err.std() == pytest.approx(step / np.sqrt(12), rel=0.02)
    assert np.array_equal(quantise(x, 0.0), x)


def test_each_run_gets_its_own_constant_offset():
    runs = np.zeros((4000, 50, 2))
    y = Sensor(offset=(1.0, -2.0), offset_std=0.3).measure_runs(runs, FS, np.random.default_rng(2))
    assert np.allclose(y, y[:, :1, :])  # constant within a run
    per_run = y[:, 0, :]
    assert per_run.mean(axis=0) == pytest.approx([1.0, -2.0], abs=0.03)
    assert per_run.std(axis=0) == pytest.approx([0.3, 0.3], rel=0.05)
    assert len(np.unique(per_run[:, 0])) == 4000


def test_drift_is_linear_in_time_with_a_slope_drawn_each_run():
    y = Sensor(drift_std=0.01).measure_runs(np.zeros((3, 1001)), FS, np.random.default_rng(3))
    t = np.arange(1001) / FS
    slopes = y[:, -1] / t[-1]
    assert np.allclose(y, slopes[:, None] * t) and len(set(np.round(slopes, 12))) == 3


def test_saturation_clips_after_noise_and_quantisation_comes_last():
    x = np.full(1000, 5.0)
    y = Sensor(noise_std=0.5, saturation=4.0, resolution=0.25).measure(x, FS, np.random.default_rng(4))
    assert y.max() == 4.0 and np.allclose(y / 0.25, np.round(y / 0.25))


def test_a_seeded_stream_gives_the_same_reading_and_another_seed_another():
    s = Sensor(noise_std=0.1, noise_band=50.0, offset_std=0.2, drift_std=0.01, resolution=1e-3)
    x = _true(5000)
    a, b = (s.measure(x, FS, np.random.default_rng(7)) for _ in range(2))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, s.measure(x, FS, np.random.default_rng(8)))


def test_noise_density_to_std():
    assert noise_std_from_density(0.01, 100.0) == pytest.approx(0.1)


@pytest.mark.parametrize("kw, match", [
    (dict(noise_std=-0.1), "noise_std must be >= 0"),
    (dict(resolution=float("nan")), "resolution must be a finite"),
    (dict(noise_band=0.0), "noise_band must be > 0"),
    (dict(saturation=-1.0), "saturation must be > 0"),
    (dict(offset_std="a"), "offset_std must be a number"),
    (dict(noise_band=(10.0, 20.0)), "noise_band must be one number"),
])
def test_bad_sensor_values_are_refused_with_the_field_named(kw, match):
    with pytest.raises(ValueError, match=match):
        Sensor(**kw)


def test_bad_measurements_are_refused():
    with pytest.raises(ValueError, match="pass rng"):
        Sensor(noise_std=0.1).measure(np.zeros(10), FS)
    with pytest.raises(ValueError, match="Nyquist"):
        Sensor(noise_std=0.1, noise_band=600.0).measure(np.zeros(10), FS, np.random.default_rng(0))
    with pytest.raises(ValueError, match="fs must be"):
        Sensor().measure(np.zeros(10), 0.0)
    with pytest.raises(ValueError, match=r"\(N,\) or \(N, channels\)"):
        Sensor().measure(np.zeros((2, 3, 4)), FS)
