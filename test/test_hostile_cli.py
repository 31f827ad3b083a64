"""
A careless or hostile user of the command line: every bad input is one ``error:`` line, exit 2.

Each case runs a command in-process with a hostile file or argument (non-UTF-8 data, huge or
non-finite numbers, directories and special files for inputs and outputs, invalid ROS names,
recorded QoS that makes no sense); the command must neither raise nor print a traceback, and
must say what is wrong in one line.  Special files that could block (a FIFO) are tried in a
child process with a time limit.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import tracemalloc

from mount_analysis.cli import main as cli
from mount_analysis.logs.chunk_bound import MAX_CHUNK_BYTES
from mount_analysis.logs.writer import McapRecorder
from mount_analysis.params import load_parameters_file, parameters_to_yaml
import pytest
from synthetic_log import write_decompression_bomb

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG_DIR = REPO_ROOT / 'config'
FOCALIZED = str(CONFIG_DIR / 'focalized.yaml')
HYDRAULIC_CSV = REPO_ROOT / 'docs' / 'hydraulic_mount_m1.csv'
CHILD_TIMEOUT_S = 60


def assert_one_error_line(status: int, err: str) -> None:
    """Exit 2 and exactly one stderr line, an ``error:`` line (warnings aside)."""
    lines = [line for line in err.splitlines() if ': warning: ' not in line]
    assert 'Traceback' not in err
    assert status == 2, err
    assert len(lines) == 1 and ': error: ' in lines[0], err


def run(capsys, *argv: str) -> tuple[int, str]:
    """Run ``mount-analysis ARGV`` in-process; return (status, stderr)."""
    status = cli.main([str(a) for a in argv])
    return status, capsys.readouterr().err


def csv_with(tmp_path: Path, name: str, transform) -> Path:
    """Write the example mount CSV changed by ``transform(text) -> text`` (or bytes)."""
    text = HYDRAULIC_CSV.read_text()
    changed = transform(text)
    path = tmp_path / name
    if isinstance(changed, bytes):
        path.write_bytes(changed)
    else:
        path.write_text(changed)
    return path


def config_with(tmp_path: Path, name: str, **changes) -> Path:
    """Write config/focalized.yaml with flat parameters changed."""
    params = load_parameters_file(FOCALIZED)
    params.update(changes)
    path = tmp_path / name
    path.write_text(parameters_to_yaml(params))
    return path


def second_data_line(text: str, replace) -> str:
    """Return the CSV text with its first data line's fields changed by ``replace``."""
    lines = text.splitlines()
    index = next(i for i, line in enumerate(lines) if line and line[0].isdigit())
    lines[index] = ','.join(replace(lines[index].split(',')))
    return '\n'.join(lines) + '\n'


# -- fit-mount -----------------------------------------------------------------------------

FIT_MOUNT_CASES = {
    'non_utf8_csv': lambda text: text.encode() + b'\xff\xfe,1,2\n',
    'huge_values': lambda text: second_data_line(text, lambda f: [f[0], '1e300', f[2]]),
    'huge_frequency': lambda text: second_data_line(text, lambda f: ['1e300', f[1], f[2]]),
    'long_field': lambda text: second_data_line(text, lambda f: [f[0], '1' * 200_000, f[2]]),
}


@pytest.mark.parametrize('case', sorted(FIT_MOUNT_CASES))
def test_fit_mount_hostile_data(tmp_path, capsys, case):
    """A CSV the fit cannot use is refused in one line (was: tracebacks)."""
    path = csv_with(tmp_path, f'{case}.csv', FIT_MOUNT_CASES[case])
    assert_one_error_line(*run(capsys, 'fit-mount', path, '--maxwell', '1'))


@pytest.mark.parametrize('branches', ['17', '10000000'])
def test_fit_mount_branch_count_is_bounded_by_the_node(capsys, branches):
    """More Maxwell branches than the node accepts per mount are refused before the fit."""
    status, err = run(capsys, 'fit-mount', HYDRAULIC_CSV, '--maxwell', branches)
    assert_one_error_line(status, err)
    assert '--maxwell' in err


@pytest.mark.parametrize('name', ['a.b', '', 'm1: {x: 1}', '1m', 'm' * 300])
def test_fit_mount_mount_names_follow_the_node(tmp_path, capsys, name):
    """--mount takes only names the node accepts in mount_names (was: files it refuses)."""
    out = tmp_path / 'fit.yaml'
    status, err = run(capsys, 'fit-mount', HYDRAULIC_CSV, '--maxwell', '1', '--mount', name,
                      '--out', out)
    assert_one_error_line(status, err)
    assert '--mount' in err and not out.exists()


def test_fit_mount_names_the_node_accepts_are_written(tmp_path, capsys):
    """The check is not a blanket refusal: a valid name gives a file the node loads."""
    out = tmp_path / 'fit.yaml'
    status, err = run(capsys, 'fit-mount', HYDRAULIC_CSV, '--maxwell', '1', '--mount',
                      'rear_left', '--out', out)
    assert status == 0, err
    assert 'mounts.rear_left.maxwell_stiffness' in load_parameters_file(out)


def amplitude_csv(tmp_path: Path, name: str, amplitudes, rows_per_amplitude: int = 5) -> Path:
    """Write the example curve's rows (cycled) at each of ``amplitudes`` (text cells allowed)."""
    curve = [line for line in HYDRAULIC_CSV.read_text().splitlines() if line and line[0].isdigit()]
    lines = [curve[i % len(curve)] for i in range(rows_per_amplitude)]
    text = 'frequency_hz,amplitude_m,stiffness_n_per_m,loss_angle_deg\n'
    for amplitude in amplitudes:
        for line in lines:
            f, k, angle = line.split(',')
            text += f'{f},{amplitude},{k},{angle}\n'
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize('case, amplitudes, options, message', [
    ('one_amplitude_payne', ['1e-3'], [], 'Payne model needs at least 4'),
    ('three_amplitudes_payne', ['1e-4', '1e-3', '2e-3'], [], 'Payne model needs at least 4'),
    ('one_amplitude_decoupler', ['1e-3'], ['--no-payne'], 'decoupler needs at least 2'),
    ('negative_amplitude', ['1e-4', '-1e-3', '2e-3', '3e-3'], [], 'amplitudes must be'),
    ('nan_amplitude', ['1e-4', 'nan', '2e-3', '3e-3'], [], 'amplitudes must be'),
    ('inf_amplitude', ['1e-4', 'inf', '2e-3', '3e-3'], [], 'amplitudes must be'),
    ('millimetres', ['0.1', '0.5', '1', '2'], [], 'not millimetres'),
    ('text_amplitude', ['1e-4', 'one mm', '2e-3', '3e-3'], [], 'not a number'),
    ('too_many_amplitudes', [f'{1e-4 * (i + 1):g}' for i in range(17)], [], 'at most 16'),
])
def test_fit_mount_hostile_amplitudes(tmp_path, capsys, case, amplitudes, options, message):
    """Amplitude data the amplitude models cannot use: one error line, exit 2, before fitting."""
    path = amplitude_csv(tmp_path, f'{case}.csv', amplitudes)
    status, err = run(capsys, 'fit-mount', path, '--maxwell', '0', '--track', *options)
    assert_one_error_line(status, err)
    assert message in err


def test_fit_mount_row_count_is_bounded(tmp_path, capsys):
    """More rows than MAX_DATA_ROWS are refused before the fit (its cost grows with them)."""
    path = amplitude_csv(tmp_path, 'huge.csv', ['1e-4', '2e-4', '5e-4', '1e-3'], 1001)
    status, err = run(capsys, 'fit-mount', path, '--maxwell', '0', '--track')
    assert_one_error_line(status, err)
    assert 'at most 4000 data rows' in err


# -- sweep ---------------------------------------------------------------------------------

@pytest.mark.parametrize('vary', [
    'body.mass=nan,50', 'body.mass=1e308,50', 'body.mass=-50,50', 'body.mass=1e300,50',
    'body.mass=inf,50',
    'mounts.m1.stiffness[0]=-840000,840000',
    'mounts.m1.damping[0]=-1e6,300',
    'mounts.m1.position[0]=1e6,0.318',
    'mounts.m1.stiffness_scale=-1,1',
    'mounts.m1.damping_scale=nan,1',
])
def test_sweep_values_follow_the_parameter_rules(capsys, vary):
    """A --vary value that a parameters file could not hold is refused, naming the parameter."""
    status, err = run(capsys, 'sweep', FOCALIZED, '--vary', vary)
    assert_one_error_line(status, err)
    parameter = vary.split('=')[0].split('[')[0].replace('_scale', '')
    assert parameter in err, err


def test_sweep_of_valid_values_still_runs(capsys):
    """The rules do not refuse a sweep a parameters file could hold."""
    status, err = run(capsys, 'sweep', FOCALIZED, '--vary', 'body.mass=40,60')
    assert status == 0, err


# -- animate -------------------------------------------------------------------------------

def rigid_config(tmp_path: Path) -> Path:
    """Return a config whose axial-only mounts leave rigid-body modes (allowed)."""
    params = load_parameters_file(FOCALIZED)
    for name in params['mount_names']:
        params[f'mounts.{name}.stiffness'] = [840000.0, 0.0, 0.0]
    params['analysis.allow_rigid_body_modes'] = True
    path = tmp_path / 'rigid.yaml'
    path.write_text(parameters_to_yaml(params))
    return path


def test_animate_of_a_rigid_body_mode(tmp_path, capsys):
    """A zero-frequency mode has no period to animate (was: ZeroDivisionError)."""
    status, err = run(capsys, 'animate', rigid_config(tmp_path), '--mode', '1', '--out',
                      tmp_path / 'mode.gif', '--frames', '4')
    assert_one_error_line(status, err)


@pytest.mark.parametrize('out', ['directory', '/dev/full', 'mode.mp4'])
def test_animate_to_an_unusable_output(tmp_path, capsys, out):
    """--out a directory, a full device or a format that is not GIF: one error line."""
    target = {'directory': tmp_path, 'mode.mp4': tmp_path / 'mode.mp4'}.get(out, out)
    status, err = run(capsys, 'animate', FOCALIZED, '--mode', '1', '--out', target,
                      '--frames', '4')
    assert_one_error_line(status, err)
    assert '--out' in err


# -- call ----------------------------------------------------------------------------------

@pytest.mark.parametrize('arguments', [
    ['--node', 'not a node!'], ['--node', '/1mount'], ['--node', ''],
    ['--timeout', '1e300'], ['--timeout', 'inf'],
])
def test_call_with_invalid_arguments(monkeypatch, capsys, arguments):
    """An invalid node name or a timeout beyond the bound is refused before any ROS call."""
    from rostest_utils import domain_id

    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id(75)))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    assert_one_error_line(*run(capsys, 'call', 'get_modes', *arguments))


# -- tra, modes ----------------------------------------------------------------------------

@pytest.mark.parametrize('command', ['tra', 'modes'])
@pytest.mark.parametrize('config', ['directory', '/proc/self/mem', '/dev/null', 'missing'])
def test_analysis_of_a_file_that_is_not_a_config(tmp_path, capsys, command, config):
    """A directory, /proc/self/mem, an empty device or a missing file: one error line."""
    path = {'directory': tmp_path, 'missing': tmp_path / 'missing.yaml'}.get(config, config)
    assert_one_error_line(*run(capsys, command, path))


# -- replay --------------------------------------------------------------------------------

def write_log_with_channel(path: Path, topic: str, qos: str | None) -> None:
    """Write a small MCAP log with one WrenchStamped channel of ``topic`` and ``qos``."""
    from rclpy.serialization import serialize_message
    from geometry_msgs.msg import WrenchStamped

    data = serialize_message(WrenchStamped())
    with McapRecorder(path) as recorder:
        kwargs = {} if qos is None else {'offered_qos_profiles_yaml': qos}
        channel = recorder.add_channel(topic, 'geometry_msgs/msg/WrenchStamped', **kwargs)
        for i in range(3):
            recorder.write(channel, data, 1000 + i)


@pytest.mark.parametrize('topic, qos', [
    ('not a topic!', None),
    ('/torque', '- depth: abc\n'),
    ('/torque', '- depth: 1e30\n'),
    ('/torque', '- depth: [1, 2]\n'),
    ('/torque', '- depth: -5\n'),
])
def test_replay_publish_of_a_hostile_log(tmp_path, monkeypatch, capsys, topic, qos):
    """A recorded topic name ROS refuses or a QoS depth that is no depth: one error line."""
    from rostest_utils import domain_id

    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id(76)))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    path = tmp_path / 'hostile.mcap'
    write_log_with_channel(path, topic, qos)
    status, err = run(capsys, 'replay', path, '--publish', '--delay', '0')
    assert_one_error_line(status, err)
    assert (topic if qos is None else 'depth') in err


@pytest.mark.parametrize('special', ['fifo', '/dev/zero', 'directory'])
def test_replay_refuses_special_files_without_blocking(tmp_path, special):
    """A FIFO (nobody writing), a device or a directory: refused at once (was: a FIFO hung)."""
    path = {'directory': tmp_path}.get(special, special)
    if special == 'fifo':
        path = tmp_path / 'log.mcap'
        os.mkfifo(path)
    done = subprocess.run([sys.executable, '-m', 'mount_analysis.cli.main', 'replay', str(path),
                           '--check'], capture_output=True, text=True, timeout=CHILD_TIMEOUT_S,
                          cwd=REPO_ROOT)
    assert_one_error_line(done.returncode, done.stderr)
    assert 'not a regular file' in done.stderr


def test_replay_refuses_a_decompression_bomb(tmp_path, capsys):
    """A 30 kB file of one 600 MB zstd chunk: refused in one line, nothing decompressed."""
    path = tmp_path / 'bomb.mcap'
    write_decompression_bomb(path, 600_000_000)
    assert path.stat().st_size < 40_000
    for check in ([], ['--check']):
        tracemalloc.start()
        try:
            status, err = run(capsys, 'replay', path, '--no-progress', *check)
            _, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        assert_one_error_line(status, err)
        assert f'more than the {MAX_CHUNK_BYTES} bytes' in err
        assert peak < MAX_CHUNK_BYTES, peak


def test_replay_reads_a_chunk_within_the_bound(tmp_path, capsys):
    """The bound refuses only what is above it: a chunk of 1 MB zeros is read (and skipped)."""
    path = tmp_path / 'zeros.mcap'
    write_decompression_bomb(path, 1_000_000)
    status, err = run(capsys, 'replay', path, '--no-progress')
    assert status == 0, err
