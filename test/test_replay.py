"""
Tests of the replay executable and mount_analysis.logs on logs written in the test.

The logs are written with the recorder and rclpy's serializer (no ROS graph).  Their responses
come from :func:`mount_analysis.response.sampled_response` (the batch ZOH solver) and the mount
wrenches from the per-mount matrices, not from the node's event-driven simulation, so that
``--check`` compares two implementations.  The FRF estimate is compared with the model FRF.
"""

import json
import os
from pathlib import Path
import shutil

from geometry_msgs.msg import WrenchStamped
from mcap.writer import Writer
from mount_analysis import __version__
from mount_analysis.cli import replay
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.logs.format import info_metadata, INFO_RECORD, MODEL_RECORD
from mount_analysis.logs.format import model_metadata
from mount_analysis.logs.reader import read_log
from mount_analysis.model import DOF_NAMES
from mount_analysis.operating_point import operating_system
from mount_analysis.params import configuration_from_parameters, load_configuration
from mount_analysis.params import parameters_from_configuration
from mount_analysis.logs.writer import McapRecorder
from mount_analysis.response import sampled_response
from mount_analysis.torque_signals import sweep
import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized_hydraulic.yaml'
START_NS = 1_700_000_000 * 10**9
TOPICS = {'torque_topic': '/torque', 'response_topic': '/mount_analysis/response',
          'mount_force_prefix': '/mount_analysis/mounts/', 'modes_topic': '/mount_analysis/modes',
          'diagnostics_topic': '/diagnostics'}
WRENCH = 'geometry_msgs/msg/WrenchStamped'


def _stamp(message, ns):
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(int(ns), 10**9)


def _segment(config, torque, dt, start=None):
    """
    Return (forces, q, v, mount wrenches, end) by the node's rule: state at t_k, force held.

    ``start`` is (state, force) at the sample before the segment, whose step into the
    segment's first sample already uses this segment's model (a change applies from the next
    message on).
    """
    forces = np.zeros((torque.size, 6))
    forces[:, 3:] = np.outer(torque, config.system.torque_axis)
    held, offset, initial = forces, 0, None
    if start is not None:
        held, offset, initial = np.vstack([start[1], forces]), 1, start[0]
    system = operating_system(config)  # the model the node simulates
    response = sampled_response(system.matrices(), held, dt, initial)
    q = response.q[offset:offset + torque.size]
    v = response.velocity[offset:offset + torque.size]
    design = system.design()
    stiffness = design.mount_stiffness_matrices()[0]
    damping = design.mount_damping_matrices()[0]
    wrenches = np.einsum('nij,kj->kni', stiffness, q) + np.einsum('nij,kj->kni', damping, v)
    return forces, q, v, wrenches, (np.concatenate([q[-1], v[-1]]), forces[-1])


def write_log(path, torque, rate_hz, config=None, *, model=True, info=True, change=None,
              mounts=True, tamper=None):
    """
    Write a node-like log of ``torque`` (N m about the torque axis) sampled at ``rate_hz``.

    ``change=(k, changed_config, record_it)`` switches the model from sample k on;
    ``tamper=(k, dof, factor)`` scales one recorded position.
    """
    config = config or load_configuration(CONFIG)
    period_ns = round(1e9 / rate_hz)
    dt = period_ns * 1e-9
    splits = [(0, torque.size, config)]
    if change is not None:
        splits = [(0, change[0], config), (change[0], torque.size, change[1])]
    with McapRecorder(path) as recorder:
        if info:
            recorder.add_metadata(INFO_RECORD, info_metadata(__version__, '/mount_analysis',
                                                             START_NS, TOPICS))
        if model:
            analysis = analyse(config)
            recorder.add_metadata(MODEL_RECORD, model_metadata(
                config, {'modes': modes_document(analysis), 'tra': tra_document(analysis)},
                START_NS - 1, 'start', __version__))
        torque_channel = recorder.add_channel('/torque', WRENCH)
        response_channel = recorder.add_channel('/mount_analysis/response',
                                                'sensor_msgs/msg/JointState')
        mount_channels = {name: recorder.add_channel(f'/mount_analysis/mounts/{name}/force',
                                                     WRENCH)
                          for name in config.system.mount_names} if mounts else {}
        state = None
        for begin, end, segment_config in splits:
            forces, q, v, wrenches, final = _segment(segment_config, torque[begin:end], dt,
                                                     state)
            if begin and change[2]:
                recorder.add_metadata(MODEL_RECORD, model_metadata(
                    segment_config, {}, START_NS + begin * period_ns - 10, 'parameter_change',
                    __version__))
            if tamper is not None and begin <= tamper[0] < end:
                q = q.copy()
                q[tamper[0] - begin, tamper[1]] *= tamper[2]
            for i in range(end - begin):
                stamp = START_NS + (begin + i) * period_ns
                wrench = WrenchStamped()
                _stamp(wrench, stamp)
                wrench.header.frame_id = 'powertrain'
                wrench.wrench.torque.x, wrench.wrench.torque.y, wrench.wrench.torque.z = \
                    forces[i, 3:].tolist()
                recorder.write(torque_channel, serialize_message(wrench), stamp + 1000, stamp)
                joints = JointState(name=list(DOF_NAMES), position=q[i].tolist(),
                                    velocity=v[i].tolist(), effort=forces[i].tolist())
                _stamp(joints, stamp)
                joints.header.frame_id = 'powertrain'
                recorder.write(response_channel, serialize_message(joints), stamp + 2000, stamp)
                for n, name in enumerate(segment_config.system.mount_names if mounts else ()):
                    force = WrenchStamped()
                    force.header = joints.header
                    w = wrenches[i, n].tolist()
                    force.wrench.force.x, force.wrench.force.y, force.wrench.force.z = w[:3]
                    force.wrench.torque.x, force.wrench.torque.y, force.wrench.torque.z = w[3:]
                    recorder.write(mount_channels[name], serialize_message(force),
                                   stamp + 3000, stamp)
            state = final
    return config


def broadband(count, seed=1):
    """Return a smooth random torque (N m): filtered noise plus a harmonic."""
    rng = np.random.default_rng(seed)
    noise = np.convolve(rng.standard_normal(count + 20), np.ones(20) / 20, 'valid')[:count]
    return 20.0 * noise + 5.0 * np.sin(np.arange(count) * 0.05)


def run_replay(capsys, *args):
    code = replay.main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def run_json(capsys, *args):
    code, out, err = run_replay(capsys, *args, '--json')
    return code, json.loads(out), err


# ---------------------------------------------------------------------------------------------


def test_summary_document(tmp_path, capsys):
    path = tmp_path / 'run.mcap'
    config = write_log(path, broadband(300), 1000.0)
    code, document, _ = run_json(capsys, path)
    assert code == 0
    assert document['schema'] == 'mount_analysis/replay/1'
    topics = {t['topic']: t for t in document['topics']}
    assert topics['/torque']['type'] == WRENCH and topics['/torque']['count'] == 300
    assert topics['/mount_analysis/response']['type'] == 'sensor_msgs/msg/JointState'
    assert {t['schema_encoding'] for t in topics.values()} == {'ros2msg'}
    assert {t['message_encoding'] for t in topics.values()} == {'cdr'}
    assert len(topics) == 2 + len(config.system.mount_names)
    assert document['message_count'] == 300 * (2 + len(config.system.mount_names))
    assert document['duration_s'] == pytest.approx(0.299, abs=1e-5)
    assert not document['truncated'] and document['problems'] == []
    model = document['model']
    assert model['parameters'] == json.loads(json.dumps(parameters_from_configuration(config)))
    assert model['mount_names'] == list(config.system.mount_names)
    assert model['version'] == __version__ and model['changes'] == []
    assert document['recording']['torque_topic'] == '/torque'
    code, text, _ = run_replay(capsys, path)
    assert code == 0 and '/mount_analysis/response' in text and 'complete' in text


def test_check_agrees_with_an_independent_zoh_solution(tmp_path, capsys):
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(2000), 1000.0)
    code, document, _ = run_json(capsys, path, '--check')
    result = document['check']
    assert code == 0, result
    assert result['ok'] and result['accepted'] == result['compared'] == 2000
    assert result['max_relative_deviation'] < 1e-11
    code, text, _ = run_replay(capsys, path, '--check')
    assert code == 0 and 'OK' in text


def test_check_simulates_the_model_at_the_recorded_operating_amplitude(tmp_path, capsys):
    """A node at simulation.operating_amplitude_m simulates its linearised model; --check too."""
    values = parameters_from_configuration(load_configuration(CONFIG))
    values['mounts.m1.payne'] = [0.5, 2e-4, 0.6]
    values['simulation.operating_amplitude_m'] = 1e-3
    config = configuration_from_parameters(values)
    linear = operating_system(config)
    assert linear.mounts[0].stiffness[0] < config.system.mounts[0].stiffness[0]
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(1000), 1000.0, config)
    code, document, _ = run_json(capsys, path, '--check')
    assert code == 0, document['check']
    assert document['check']['max_relative_deviation'] < 1e-11


def test_check_finds_a_changed_sample(tmp_path, capsys):
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(500), 1000.0, tamper=(321, 3, 1.0 + 1e-6))
    code, document, _ = run_json(capsys, path, '--check')
    assert code == replay.EXIT_MISMATCH
    assert 1e-8 < document['check']['max_relative_deviation'] < 1e-5
    assert not document['check']['ok']


def test_check_applies_recorded_parameter_changes(tmp_path, capsys):
    config = load_configuration(CONFIG)
    parameters = parameters_from_configuration(config)
    heavier = dict(parameters, **{'body.mass': 70.0})
    from mount_analysis.params import configuration_from_parameters
    changed = configuration_from_parameters(heavier)
    path = tmp_path / 'changed.mcap'
    write_log(path, broadband(800), 1000.0, config, change=(400, changed, True))
    code, document, _ = run_json(capsys, path, '--check')
    assert code == 0 and document['check']['max_relative_deviation'] < 1e-11
    assert document['model']['changes'][0]['changed'] == {'body.mass': 70.0}
    unrecorded = tmp_path / 'unrecorded.mcap'
    write_log(unrecorded, broadband(800), 1000.0, config, change=(400, changed, False))
    code, document, _ = run_json(capsys, unrecorded, '--check')
    assert code == replay.EXIT_MISMATCH and document['check']['max_relative_deviation'] > 1e-3


def test_frf_of_a_sweep_recovers_the_model(tmp_path, capsys):
    path = tmp_path / 'sweep.mcap'
    rate, duration = 500.0, 20.0
    t = np.arange(int(rate * duration)) / rate
    write_log(path, sweep(t, 10.0, 0.5, 100.0, duration), rate, mounts=False)
    plot = tmp_path / 'frf.png'
    code, document, _ = run_json(capsys, path, '--frf', plot)
    assert code == 0
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    frf = document['frf']
    assert frf['band_hz'] == [1.0, 80.0] and frf['sample_rate_hz'] == pytest.approx(rate)
    nonzero = {name: f for name, f in frf['dofs'].items() if not f['zero']}
    # Torque about x on a y-symmetric engine: x, z, theta_y stay at rest.
    assert set(nonzero) == {'y', 'theta_x', 'theta_z'}
    for name, figures in nonzero.items():
        assert figures['counted'] > 50, name
        assert figures['max_relative_error'] < 0.05, (name, figures)
        assert figures['min_coherence'] > 0.95, (name, figures)
    code, text, _ = run_replay(capsys, path, '--frf', plot, '--f-min', '5', '--f-max', '60')
    assert code == 0 and 'H1 over 5-60 Hz' in text


def test_not_an_mcap_file_is_unusable(tmp_path, capsys):
    text_file = tmp_path / 'notes.mcap'
    text_file.write_text('hello\n')
    code, out, err = run_replay(capsys, text_file)
    assert code == replay.EXIT_UNUSABLE and 'not an MCAP file' in err and out == ''
    empty = tmp_path / 'empty.mcap'
    empty.write_bytes(b'')
    assert run_replay(capsys, empty)[0] == replay.EXIT_UNUSABLE
    code, _, err = run_replay(capsys, tmp_path / 'missing.mcap')
    assert code == replay.EXIT_UNUSABLE and 'missing.mcap' in err


def test_truncated_file_is_summarised_with_a_warning(tmp_path, capsys):
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(3000), 1000.0)
    cut = tmp_path / 'cut.mcap'
    shutil.copyfile(path, cut)
    os.truncate(cut, int(os.path.getsize(path) * 0.6))
    code, document, err = run_json(capsys, cut)
    assert code == 0 and document['truncated'] and 'truncated' in err
    counts = {t['topic']: t['count'] for t in document['topics']}
    assert 0 < counts['/torque'] < 3000
    assert document['model'] is not None
    code, document, _ = run_json(capsys, cut, '--check')
    assert code == 0, document['check']
    assert document['check']['max_relative_deviation'] < 1e-11
    assert 0 < document['check']['compared'] < 3000


def test_log_without_model_metadata(tmp_path, capsys):
    path = tmp_path / 'bare.mcap'
    write_log(path, broadband(100), 1000.0, model=False, info=False)
    code, document, err = run_json(capsys, path)
    assert code == 0 and document['model'] is None and 'no usable model metadata' in err
    assert {t['topic'] for t in document['topics']} >= {'/torque', '/mount_analysis/response'}
    code, out, err = run_replay(capsys, path, '--check')
    assert code == replay.EXIT_UNUSABLE and '--check: needs the recorded model' in err
    assert '/torque' in out
    code, _, err = run_replay(capsys, path, '--frf', tmp_path / 'x.png')
    assert code == replay.EXIT_UNUSABLE and '--frf: needs the recorded model' in err


def test_unknown_schema_is_reported_and_the_rest_read(tmp_path, capsys):
    path = tmp_path / 'mixed.mcap'
    with open(path, 'wb') as stream:
        writer = Writer(stream)
        writer.start('ros2', 'test')
        schema = writer.register_schema('pkg/msg/Thing', 'protobuf', b'\x00\x01')
        channel = writer.register_channel('/thing', 'protobuf', schema)
        for k in range(5):
            writer.add_message(channel, START_NS + k, b'\x01\x02', START_NS + k)
        writer.finish()
    code, document, err = run_json(capsys, path)
    assert code == 0
    assert document['topics'][0]['topic'] == '/thing' and document['topics'][0]['count'] == 5
    assert any('/thing' in problem and 'not supported' in problem
               for problem in document['problems'])


def test_progress_bar_for_long_files(tmp_path, capsys, monkeypatch):
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(200), 1000.0)
    monkeypatch.setattr(replay, 'PROGRESS_MIN_BYTES', 0)
    code, _, err = run_replay(capsys, path)
    assert code == 0 and 'reading' in err
    code, _, err = run_replay(capsys, path, '--no-progress')
    assert code == 0 and 'reading' not in err


def test_log_reads_back_what_the_writer_wrote(tmp_path):
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(50), 1000.0)
    log = read_log(path)
    stamps = [publish for _, publish, _ in log.decoded('/mount_analysis/response')]
    assert stamps == [START_NS + k * 1_000_000 for k in range(50)]


def test_cli_subcommand(tmp_path, capsys):
    from mount_analysis.cli import main as cli
    path = tmp_path / 'run.mcap'
    write_log(path, broadband(300), 1000.0)
    assert cli.main(['replay', str(path), '--json', '--check']) == 0
    document = json.loads(capsys.readouterr().out)
    assert document['schema'] == 'mount_analysis/replay/1' and document['check']['ok']


def test_replay_events_are_typed_and_ordered_change_then_reset():
    """At one time a parameter change applies before a reset; events come in time order."""
    from types import SimpleNamespace

    from mount_analysis.logs.check import EventKind, metadata_events
    from mount_analysis.logs.format import RESET_RECORD

    log = SimpleNamespace(metadata_records=lambda name: (
        [{'time_ns': '20'}, {'time_ns': '5'}] if name == RESET_RECORD else []))
    records = [SimpleNamespace(time_ns=0), SimpleNamespace(time_ns=20)]
    events = metadata_events(log, records)
    assert [(e.time_ns, e.kind) for e in events] == [
        (5, EventKind.RESET), (20, EventKind.MODEL_CHANGE), (20, EventKind.RESET)]
    assert events[1].record is records[1] and events[0].record is None
