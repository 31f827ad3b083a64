"""Tests of the torque signal generators."""

from mount_analysis import torque_signals
import numpy as np
import pytest

RATE = 2000.0


def dominant_frequency(samples, rate):
    """Return the frequency (Hz) of the largest FFT bin."""
    spectrum = np.abs(np.fft.rfft(samples * np.hanning(len(samples))))
    return np.fft.rfftfreq(len(samples), 1.0 / rate)[np.argmax(spectrum)]


def test_sample_times_are_exact_multiples():
    t = torque_signals.sample_times(5, 4.0)
    np.testing.assert_array_equal(t, [0.0, 0.25, 0.5, 0.75, 1.0])
    with pytest.raises(ValueError):
        torque_signals.sample_times(5, 0.0)


def test_harmonic_amplitude_and_frequency():
    t = torque_signals.sample_times(4000, RATE)
    x = torque_signals.harmonic(t, 30.0, 25.0)
    assert x.max() == pytest.approx(30.0, rel=1e-6)
    assert dominant_frequency(x, RATE) == pytest.approx(25.0, abs=0.5)


def test_sweep_frequency_rises_linearly():
    duration = 4.0
    t = torque_signals.sample_times(int(duration * RATE), RATE)
    x = torque_signals.sweep(t, 1.0, 10.0, 50.0, duration)
    quarter = len(x) // 4
    assert dominant_frequency(x[:quarter], RATE) == pytest.approx(15.0, abs=2.0)
    assert dominant_frequency(x[-quarter:], RATE) == pytest.approx(45.0, abs=2.0)
    assert np.abs(x).max() <= 1.0


def test_impulse_carries_the_impulse():
    x = torque_signals.impulse(100, RATE, 0.5)
    assert x.sum() / RATE == pytest.approx(0.5)
    assert np.count_nonzero(x) == 1 and x[0] == 0.5 * RATE


def test_engine_order_of_a_v6_at_idle_is_third_order():
    assert torque_signals.firing_order(6) == 3.0
    t = torque_signals.sample_times(8000, RATE)
    x = torque_signals.engine_order(t, 100.0, 800.0, 6)
    assert dominant_frequency(x, RATE) == pytest.approx(40.0, abs=0.5)
    two = torque_signals.engine_order(t, 100.0, 800.0, 6, harmonics=2)
    spectrum = np.abs(np.fft.rfft(two)) / len(two) * 2
    freqs = np.fft.rfftfreq(len(two), 1.0 / RATE)
    assert spectrum[np.argmin(abs(freqs - 80.0))] == pytest.approx(50.0, rel=1e-3)
    explicit = torque_signals.engine_order(t, 100.0, 800.0, 6, order=1.5)
    assert dominant_frequency(explicit, RATE) == pytest.approx(20.0, abs=0.5)


def test_dispatch_and_bad_mode():
    settings = {'amplitude': 2.0, 'frequency_hz': 5.0}
    np.testing.assert_array_equal(
        torque_signals.signal('harmonic', 10, RATE, settings),
        torque_signals.harmonic(torque_signals.sample_times(10, RATE), 2.0, 5.0))
    with pytest.raises(ValueError, match='mode'):
        torque_signals.signal('square', 10, RATE, settings)
    with pytest.raises(ValueError):
        torque_signals.engine_order(np.zeros(3), 1.0, 800.0, 0)
