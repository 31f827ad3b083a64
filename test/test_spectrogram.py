"""
Tests of ``replay --spectrogram``: the time-frequency map of a recorded run.

The log is written by ``test_replay.write_log`` (batch ZOH response, per-mount wrenches) for a
linear chirp; the map's ridge must follow the chirp's instantaneous frequency f0 + (f1 - f0)
t / T, known independently of the analysis, in the response and in every mount's force.
"""

from pathlib import Path

from mount_analysis.cli import replay
from mount_analysis.logs.reader import read_log
from mount_analysis.logs.spectrogram import log_spectrogram
from mount_analysis.torque_signals import sweep
import numpy as np
import pytest
from test_replay import write_log

RATE_HZ = 500.0
DURATION_S = 16.0
F0_HZ, F1_HZ = 5.0, 80.0


@pytest.fixture(scope='module')
def chirp_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Return a log of a 5-80 Hz chirp of 20 N m over 16 s at 500 Hz."""
    path = tmp_path_factory.mktemp('spectrogram') / 'chirp.mcap'
    t = np.arange(int(RATE_HZ * DURATION_S)) / RATE_HZ
    write_log(path, sweep(t, 20.0, F0_HZ, F1_HZ, DURATION_S), RATE_HZ)
    return path


def test_ridge_follows_the_chirp(chirp_log: Path) -> None:
    """At every segment the strongest frequency is the chirp's, within two bins."""
    result = log_spectrogram(read_log(chirp_log), segment=256)
    assert result.sample_rate_hz == pytest.approx(RATE_HZ)
    resolution = result.frequency_hz[1] - result.frequency_hz[0]
    assert resolution == pytest.approx(RATE_HZ / 256)
    expected = F0_HZ + (F1_HZ - F0_HZ) * result.time_s / DURATION_S
    assert sorted(result.mount_forces) == ['m1', 'm2', 'm3', 'm4']
    for power in [result.rotation, *result.mount_forces.values()]:
        ridge = result.frequency_hz[np.argmax(power, axis=0)]
        assert np.abs(ridge - expected).max() <= 2.0 * resolution
    assert len(result.damped_frequency_hz) == 6


def test_spectrogram_option_writes_the_figure(chirp_log: Path, tmp_path: Path,
                                              capsys: pytest.CaptureFixture) -> None:
    """``--spectrogram`` writes a PNG and says so; a bad segment is one error line."""
    plot = tmp_path / 'map.png'
    assert replay.main([str(chirp_log), '--spectrogram', str(plot)]) == 0
    assert f'written to {plot}' in capsys.readouterr().out
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert replay.main([str(chirp_log), '--spectrogram', str(plot), '--segment', '2']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and '--spectrogram' in err[0] and 'error:' in err[0]
