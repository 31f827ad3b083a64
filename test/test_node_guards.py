"""
Nothing a participant of the graph sends can kill the node or make its outputs non-finite.

The node runs as its own process. Each test reproduces one way the node was broken: a finite
but huge torque (the state overflowed, the ~/markers timer made a NaN rotation of it and the
node exited), random byte flips of valid torque payloads, a markers rate whose timer period
is infinite, a stream of time jumps (thousands of unthrottled warnings), a ``pickle.py`` in the
node's working directory (run by the decouple worker), and a stopped worker that outlived the
node.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from fault_utils import NODE
from hostile_utils import decouple_variables, HostileRig, isolated_context
from hostile_utils import recording_arguments
from mount_analysis.ros.markers import markers_qos
import pytest
from rclpy.serialization import serialize_message
from rostest_utils import domain_id, REPO_ROOT, ros_environment, TestClient
from rostest_utils import wait_for_service_process
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from geometry_msgs.msg import WrenchStamped

pytestmark = pytest.mark.ros

SECOND = 1_000_000_000
MILLISECOND = 1_000_000
FOCALIZED = REPO_ROOT / 'config' / 'focalized.yaml'


class GuardRig(HostileRig):
    """A :class:`HostileRig` that also keeps every ~/markers array and the responses' values."""

    def __init__(self, offset: int, extra: Any = (), params_file: Any = FOCALIZED) -> None:
        self.values: list[list[float]] = []
        self.markers: list[MarkerArray] = []
        super().__init__(offset, extra, params_file)
        self.client.node.create_subscription(MarkerArray, f'{NODE}/markers', self.markers.append,
                                             markers_qos())

    def _on_response(self, message: Any) -> None:
        super()._on_response(message)
        self.values.append(list(message.position) + list(message.velocity)
                           + list(message.effort))

    def send_raw(self, payload: bytes) -> None:
        """Publish serialized bytes on the torque topic, as they are."""
        self.torque.publish(payload)

    def alive(self) -> bool:
        """Whether the node process still runs."""
        return self.process.returncode is None


def _marker_numbers(array: MarkerArray) -> list[float]:
    numbers = []
    for marker in array.markers:
        pose = marker.pose
        numbers += [pose.position.x, pose.position.y, pose.position.z, pose.orientation.x,
                    pose.orientation.y, pose.orientation.z, pose.orientation.w]
        for point in marker.points:
            numbers += [point.x, point.y, point.z]
    return numbers


def _all_finite(values: Any) -> bool:
    return all(math.isfinite(v) for row in values for v in row)


def _wrench(stamp_ns: int, torque: float, frame: str = 'powertrain') -> WrenchStamped:
    message = WrenchStamped()
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, SECOND)
    message.header.frame_id = frame
    message.wrench.torque.x = float(torque)
    return message


@pytest.mark.parametrize('offset, params_file, torque', [
    (90, FOCALIZED, 1e160), (91, None, 1e200)])
def test_a_huge_finite_torque_is_dropped_out_of_range_and_the_node_lives(offset, params_file,
                                                                         torque):
    """torque.x = 1e160 (focalized) or 1e200 (built-in engine) made the node exit 1."""
    rig = GuardRig(offset, params_file=params_file)
    try:
        stamps = [SECOND + k * MILLISECOND for k in range(40)]
        for k, stamp in enumerate(stamps):
            rig.send(*divmod(stamp, SECOND), torque=torque if k == 20 else 100.0)
        assert rig.wait_responses(39), rig.process.stderr()
        rig.client.spin_for(0.5)  # several ~/markers frames of the state after it
        values = rig.diagnostic_values(
            lambda found: found.get('messages_dropped_out_of_range') == '1')
        alive = rig.alive()
        code = rig.stop()
        stderr = rig.process.stderr()
    finally:
        rig.close()
    assert alive, stderr
    assert code == 0 and 'Traceback' not in stderr, stderr
    assert values.get('messages_dropped_out_of_range') == '1', values
    assert values['callback_errors'] == '0'
    assert len(rig.stamps) == 39 and stamps[20] not in rig.stamps
    assert _all_finite(rig.values)
    assert rig.markers and _all_finite(_marker_numbers(array) for array in rig.markers)


def _payloads(count: int, seed: int) -> list[bytes]:
    """Return valid torque payloads, byte-flipped ones and huge but finite torques."""
    generator = random.Random(seed)
    payloads = []
    for k in range(count):
        stamp = SECOND + k * MILLISECOND
        choice = generator.random()
        torque = generator.choice([1e160, 1e200, -1e300, 1e15]) if choice < 0.05 else \
            generator.uniform(-500.0, 500.0)
        data = bytearray(serialize_message(_wrench(stamp, torque)))
        if choice > 0.4:  # flip 1 to 3 random bytes anywhere (header, stamp, frame, wrench)
            for _ in range(generator.randint(1, 3)):
                data[generator.randrange(len(data))] ^= 1 << generator.randrange(8)
        payloads.append(bytes(data))
    return payloads


def test_random_payloads_never_stop_the_node_nor_make_its_outputs_non_finite():
    """Random byte flips of valid payloads killed the node after about 1,600 of them."""
    rig = GuardRig(92)
    batches, size = 8, 400
    try:
        payloads = _payloads(batches * size, seed=19)
        for batch in range(batches):
            for payload in payloads[batch * size:(batch + 1) * size]:
                rig.send_raw(payload)
            sent = (batch + 1) * size

            def counted(found: dict[str, str]) -> bool:
                return (int(found['messages_simulated']) + int(found['messages_dropped'])
                        + int(found['lost_in_transport']) >= sent)

            values = rig.diagnostic_values(counted, timeout=20.0)
            rig.client.spin_for(0.1)
            assert rig.alive(), f'batch {batch}: {rig.process.stderr()}'
            assert counted(values), (batch, values)
            assert _all_finite(rig.values), f'batch {batch}: non-finite response'
            assert _all_finite(_marker_numbers(array) for array in rig.markers), batch
        code = rig.stop()
        stderr = rig.process.stderr()
    finally:
        rig.close()
    assert code == 0 and 'Traceback' not in stderr, stderr
    assert int(values['messages_dropped_out_of_range']) > 0
    assert int(values['messages_simulated']) > batches * size / 2


def test_a_markers_rate_with_an_infinite_period_is_refused_and_markers_go_on():
    """visualization.rate_hz 1e-300 was accepted; after setting 30 again no markers came."""
    rig = GuardRig(93)
    try:
        for rate in (1e-300, 1e-10, 1e-3):
            result = rig.services.set_atomically({'visualization.rate_hz': rate})
            assert not result.successful and 'visualization.rate_hz' in result.reason, rate
        assert rig.services.set_atomically({'visualization.rate_hz': 30.0}).successful
        for burst in range(3):  # a frame after each burst of steps
            rig.client.spin_for(0.2)
            before = len(rig.markers)
            rig.send_ns([(burst + 1) * SECOND + k * MILLISECOND for k in range(5)])
            assert rig.wait_responses(5 * (burst + 1))
            assert rig.client.spin_until(lambda: len(rig.markers) > before, 10.0), burst
        assert rig.alive(), rig.process.stderr()
    finally:
        rig.stop()
        rig.close()


@pytest.mark.parametrize('rate', ['1e-300', '1e-10'])
def test_a_markers_rate_too_small_at_start_up_is_one_clear_error(rate):
    """At start-up 1e-300 and 1e-10 gave a traceback."""
    result = subprocess.run(
        [sys.executable, '-m', 'mount_analysis.ros.node', '--ros-args', '-p',
         f'visualization.rate_hz:={rate}'], env=ros_environment(domain_id(94)),
        capture_output=True, text=True, timeout=60, cwd=str(REPO_ROOT))
    assert result.returncode == 1, result.stderr
    assert 'Traceback' not in result.stderr
    assert 'visualization.rate_hz' in result.stderr and 'at least 0.01 Hz' in result.stderr


def test_time_jump_warnings_are_throttled():
    """4,000 WARN lines in 8 s at 1 kHz: every jump back in time was logged."""
    rig = GuardRig(95)
    try:
        stamps = []
        for k in range(300):  # far ahead, then back by 999 s: a reset every second message
            stamps += [1000 * SECOND + k * MILLISECOND, SECOND + k * MILLISECOND]
        rig.send_ns(stamps)
        assert rig.wait_responses(len(stamps))
        values = rig.diagnostic_values(lambda found: int(found['time_jump_resets']) >= 300)
        stderr = rig.process.stderr()
    finally:
        rig.stop()
        rig.close()
    assert int(values['time_jump_resets']) == 300
    assert 1 <= stderr.count('jump back in time') <= 3, stderr.count('jump back in time')


def _children(pid: int) -> list[int]:
    children = []
    for task in Path(f'/proc/{pid}/task').iterdir():
        text = (task / 'children').read_text().split()
        children += [int(child) for child in text]
    return children


def _workers(pid: int) -> list[int]:
    """Return the node's children that run the worker (exec done)."""
    found = []
    for child in _children(pid):
        try:
            if b'serve_one_job' in Path(f'/proc/{child}/cmdline').read_bytes():
                found.append(child)
        except FileNotFoundError:
            pass
    return found


def _gone(pid: int) -> bool:
    try:
        state = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0]
    except FileNotFoundError:
        return True
    return state in ('Z', 'X')


def _wait(predicate: Any, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


class NodeInDirectory:
    """The node started as ``ros2 run`` starts it, in a working directory of the test's."""

    def __init__(self, offset: int, directory: Path, extra: list[str]) -> None:
        self.domain = domain_id(offset)
        env = ros_environment(self.domain)
        # -P: like a console script, the working directory is not on the node's own path.
        self.process = subprocess.Popen(
            [sys.executable, '-P', '-m', 'mount_analysis.ros.node', '--ros-args',
             '--params-file', str(REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'),
             *extra], env=env, cwd=str(directory), start_new_session=True,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.client = TestClient(self.domain, f'guard_tester{offset}')

    @property
    def returncode(self) -> int | None:
        """Return the exit code, None while running."""
        return self.process.poll()

    def stderr(self) -> str:
        """Return what the process wrote to its error output (once it ended)."""
        return self.process.stderr.read() if self.process.poll() is not None else ''

    def close(self) -> None:
        """Close the client; kill the node if it still runs."""
        self.client.close()
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        self.process.stderr.close()


def _decouple_arguments() -> list[str]:
    variables = ','.join(f'"{v}"' for v in decouple_variables())
    return ['-p', f'decouple.variables:=[{variables}]']


def test_the_decouple_worker_ignores_a_pickle_module_in_the_working_directory(tmp_path):
    """A pickle.py in the node's working directory ran when anyone called ~/decouple."""
    marker = tmp_path / 'pickle_ran'
    (tmp_path / 'pickle.py').write_text(
        f'open({str(marker)!r}, "w").close()\nraise SystemExit(3)\n')
    node = NodeInDirectory(96, tmp_path, _decouple_arguments())
    try:
        wait_for_service_process(node.client, f'{NODE}/decouple', node)
        answer = node.client.call(Trigger, f'{NODE}/decouple', Trigger.Request(), timeout=120.0)
        assert node.returncode is None
        node.process.send_signal(signal.SIGINT)
        code = node.process.wait(timeout=20)
    finally:
        node.close()
    assert not marker.exists(), 'the worker imported pickle.py from the working directory'
    assert code == 0
    assert 'ended without an answer' not in answer.message, answer.message


@pytest.mark.parametrize('ending', ['sigint', 'sigkill'])
def test_a_stopped_decouple_worker_dies_with_the_node(tmp_path, ending):
    """A SIGSTOPped decouple worker outlived the node after SIGINT."""
    node = NodeInDirectory(97, tmp_path, _decouple_arguments())
    worker = None
    try:
        wait_for_service_process(node.client, f'{NODE}/decouple', node)
        probe = node.client.node.create_client(Trigger, f'{NODE}/decouple')
        assert node.client.spin_until(probe.service_is_ready, 10.0)
        probe.call_async(Trigger.Request())
        assert node.client.spin_until(lambda: bool(_workers(node.process.pid)), 20.0)
        worker = _workers(node.process.pid)[0]
        os.kill(worker, signal.SIGSTOP)
        if ending == 'sigint':
            node.process.send_signal(signal.SIGINT)
            assert node.process.wait(timeout=20) == 0
        else:
            node.process.kill()
            node.process.wait(timeout=20)
        gone = _wait(lambda: _gone(worker), 10.0)
    finally:
        if worker is not None and not _gone(worker):
            os.kill(worker, signal.SIGKILL)
        node.close()
    assert gone, f'worker {worker} outlived the node ({ending})'


def test_a_recording_whose_directory_vanished_reports_error(tmp_path):
    """Recording into a deleted directory looked healthy; the stop named a missing file."""
    rig = GuardRig(98, recording_arguments(tmp_path, 'runs/'))
    try:
        rig.send_ns([SECOND + k * MILLISECOND for k in range(10)])
        assert rig.wait_responses(10)
        values = rig.diagnostic_values(lambda found: found['recording'] == 'on')
        path = Path(values['recording_file'])
        assert path.exists()
        for file in path.parent.iterdir():
            file.unlink()
        path.parent.rmdir()
        values = rig.diagnostic_values(lambda found: found['recording'] != 'on')
        level = rig.diagnostics.levels[f'{NODE}: recording']
        answer = rig.services.record(False)
        alive = rig.alive()
    finally:
        rig.stop()
        rig.close()
    assert alive
    assert values['recording'] == 'failed', values
    assert 'removed' in values['recording_error']
    assert level == DiagnosticStatus.ERROR
    assert not any(Path(word.strip(',:;')).name == path.name
                   for word in answer.message.split()), answer.message


def test_a_callback_error_is_handed_to_on_error_and_spinning_goes_on():
    """An exception in a callback ended the node; with on_error it is counted instead."""
    import threading

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from mount_analysis.ros.spinning import spin_until_stopped

    context = isolated_context(99)
    try:
        node = rclpy.create_node('callback_error_probe', context=context,
                                 enable_rosout=False)
        errors: list[Exception] = []
        ticks = []
        stop = threading.Event()

        def failing() -> None:
            ticks.append(1)
            if len(ticks) >= 5:
                stop.set()
            raise ZeroDivisionError('a bad callback')

        node.create_timer(0.01, failing)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spin_until_stopped(executor, stop, 0.05, lambda: None, on_error=errors.append)
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    assert len(ticks) >= 5 and len(errors) >= 4
    assert all(isinstance(error, ZeroDivisionError) for error in errors)
