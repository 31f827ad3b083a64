"""
Helpers of the fault, load and soak runs against the node process.

- :class:`StreamProcess`: ``test/torque_stream.py`` as a child process (publishing on its own
  core while the test process counts);
- :class:`ResponseCounter`: counts ``~/response`` without deserialising it (the stamp is read
  from the CDR bytes) on a reliable keep-all subscription, so that a busy test process never
  drops a response itself;
- :class:`DiagnosticsWatcher`: the node's latest ``/diagnostics`` key-values;
- :class:`NodeServices`: persistent service clients of the node (Trigger services and
  parameters);
- :func:`rss_kib`: a process's resident set size from ``/proc/PID/status``.
"""

from __future__ import annotations

import json
from pathlib import Path
import signal
import struct
import subprocess
import sys
from typing import Any, Callable, Iterable, Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from mount_analysis.ros.parameters import KIND_TYPES, spec_of
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rostest_utils import ros_environment, TestClient
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

NODE = '/mount_analysis'
NANOSECONDS = 1_000_000_000
STATUS_NAME = '/mount_analysis: TRA decoupling'
STREAM_SCRIPT = Path(__file__).resolve().parent / 'torque_stream.py'
# The documented sustainable rate: 100,000 messages through DDS on loopback with none lost
# (reliable, keep-last 1000) while the node uses about 40 % of one core (test_faults.py).
SUSTAINABLE_RATE_HZ = 2000.0
KEEP_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


class StreamProcess:
    """
    Run ``test/torque_stream.py`` on ``domain`` and collect its summary.

    Parameters
    ----------
    domain : int
        ROS domain id.
    arguments : sequence of str
        Its options, e.g. ``['--count', '1000', '--rate', '2000']``.

    """

    def __init__(self, domain: int, arguments: Sequence[str]) -> None:
        self.arguments = list(arguments)
        self.process = subprocess.Popen(
            [sys.executable, str(STREAM_SCRIPT), *self.arguments], env=ros_environment(domain),
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
        self._summary: dict[str, Any] | None = None

    @property
    def done(self) -> bool:
        """Whether the process has ended."""
        return self.process.poll() is not None

    def stop(self) -> None:
        """Ask the stream to end now (SIGTERM); it still waits for the acknowledgements."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)

    def summary(self, timeout: float = 30.0) -> dict[str, Any]:
        """Wait for the end and return the summary JSON (AssertionError if there is none)."""
        if self._summary is None:
            try:
                stdout, stderr = self.process.communicate(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                stdout, stderr = self.process.communicate()
            lines = [line for line in stdout.splitlines() if line.startswith('{')]
            assert lines, f'the torque stream printed no summary:\n{stderr}'
            self._summary = json.loads(lines[-1])
        return self._summary

    def close(self) -> None:
        """Kill the process if it still runs."""
        if self.process.poll() is None:
            self.process.kill()
        self.process.communicate()


def stream_arguments(count: int = 0, rate: float = SUSTAINABLE_RATE_HZ, start_ns: int = 0,
                     step_ns: int = 1_000_000, duration: float = 0.0,
                     wait_s: float = 20.0) -> list[str]:
    """Return the options of :class:`StreamProcess` (stamps start at ``start_ns``)."""
    arguments = ['--rate', str(rate), '--step-ns', str(step_ns), '--wait-s', str(wait_s)]
    if count:
        arguments += ['--count', str(count)]
    if duration:
        arguments += ['--duration', str(duration)]
    if start_ns:
        arguments += ['--start-ns', str(start_ns)]
    return arguments


def expected_stamps(count: int, start_ns: int, step_ns: int = 1_000_000) -> list[int]:
    """Return the stamps a stream of ``count`` messages carries."""
    return [start_ns + k * step_ns for k in range(count)]


class ResponseCounter:
    """
    Keep the stamps of every ``~/response`` message, in arrival order.

    Parameters
    ----------
    node : rclpy.node.Node
        The test-side node.
    topic : str
        The response topic.

    """

    def __init__(self, node: Any, topic: str = f'{NODE}/response') -> None:
        self.stamps: list[int] = []
        self.subscription = node.create_subscription(JointState, topic, self._on_message,
                                                     KEEP_ALL, raw=True)

    def _on_message(self, data: bytes) -> None:
        # CDR: 4-byte encapsulation header (0x00 0x01: little endian), then header.stamp.
        assert data[1] == 1, 'expected little-endian CDR'
        sec, nanosec = struct.unpack_from('<iI', data, 4)
        self.stamps.append(sec * NANOSECONDS + nanosec)

    @property
    def count(self) -> int:
        """Return the number of responses received."""
        return len(self.stamps)

    def clear(self) -> None:
        """Forget the responses received so far."""
        self.stamps = []

    def connected(self) -> bool:
        """Whether the node's response publisher is matched."""
        return self.subscription.get_publisher_count() > 0


def drive(client: TestClient, stream: StreamProcess, counter: ResponseCounter,
          during: Callable[[], bool] | None = None, timeout: float = 30.0) -> dict[str, Any]:
    """
    Spin the test node while ``stream`` runs, then until every sent message has come back.

    ``during`` is called repeatedly between spins once the first response arrived, until it
    returns True (it must not block long); the stream is then stopped, so that whatever
    ``during`` does overlaps the stream. Returns the stream's summary; the caller checks the
    counts.
    """
    first = client.spin_until(lambda: counter.count > 0 or stream.done, timeout)
    assert first, 'no response within the timeout'
    if during is not None:
        finished = client.spin_until(lambda: during() or stream.done, timeout + 60.0)
        assert not stream.done, 'the stream ended before the work done during it'
        assert finished
        stream.stop()
    assert client.spin_until(lambda: stream.done, timeout + 120.0), 'the stream did not end'
    summary = stream.summary()
    client.spin_until(lambda: counter.count >= summary['sent'], timeout)
    client.spin_for(0.2)  # a duplicate would arrive now
    return summary


class DiagnosticsWatcher:
    """
    Keep the key-values of the node's latest ``/diagnostics`` status.

    Parameters
    ----------
    node : rclpy.node.Node
        The test-side node.

    """

    def __init__(self, node: Any) -> None:
        self.received = 0
        self.values: dict[str, str] = {}
        self.level: int | None = None
        self.levels: dict[str, bytes] = {}  # the latest level of every status, by name
        self.subscription = node.create_subscription(DiagnosticArray, '/diagnostics',
                                                     self._on_message, 10)

    def _on_message(self, message: DiagnosticArray) -> None:
        for status in message.status:
            self.levels[status.name] = status.level
            if status.name == STATUS_NAME:
                self.values = {kv.key: kv.value for kv in status.values}
                self.level = status.level
                self.received += 1

    def next(self, client: TestClient, timeout: float = 5.0) -> dict[str, str]:
        """Wait for a status published after now and return its key-values."""
        seen = self.received
        assert client.spin_until(lambda: self.received > seen, timeout), 'no /diagnostics'
        return dict(self.values)

    def counters(self, client: TestClient) -> dict[str, int]:
        """Return the message counters of the next status, as integers."""
        return {key: int(value) for key, value in self.next(client).items()
                if key.startswith('messages_')}

    def wait_for(self, client: TestClient, predicate: Callable[[dict[str, str]], bool],
                 timeout: float = 10.0) -> dict[str, str]:
        """Wait until a status satisfies ``predicate``; return it (the last one if none)."""
        client.spin_until(lambda: bool(self.values) and predicate(self.values), timeout)
        return dict(self.values)


def counter_changes(before: Mapping[str, int], after: Mapping[str, int]) -> dict[str, int]:
    """Return after - before per counter."""
    return {key: after[key] - before.get(key, 0) for key in after}


class NodeServices:
    """
    Persistent clients of the node's Trigger, SetBool and parameter services.

    Parameters
    ----------
    client : TestClient
        The test-side node and executor (spun while waiting).
    node : str
        The node's fully qualified name.
    timeout : float
        Seconds to wait for a service and for an answer.

    """

    def __init__(self, client: TestClient, node: str = NODE, timeout: float = 15.0) -> None:
        self.client = client
        self.timeout = timeout
        self._clients = {}
        for name, kind in (('get_modes', Trigger), ('get_tra_status', Trigger),
                           ('reset', Trigger), ('record', SetBool),
                           ('set_parameters', SetParameters),
                           ('set_parameters_atomically', SetParametersAtomically),
                           ('get_parameters', GetParameters)):
            self._clients[name] = client.node.create_client(kind, f'{node}/{name}')
        assert client.spin_until(
            lambda: all(c.service_is_ready() for c in self._clients.values()), timeout), \
            'the node services are not available'

    def call(self, name: str, request: Any) -> Any:
        """Call service ``name`` and return the response (AssertionError on a timeout)."""
        future = self._clients[name].call_async(request)
        assert self.client.spin_until(future.done, self.timeout), f'{name} did not answer'
        return future.result()

    def trigger(self, name: str) -> Trigger.Response:
        """Call a Trigger service."""
        return self.call(name, Trigger.Request())

    def document(self, name: str) -> dict[str, Any]:
        """Return the parsed JSON of a successful Trigger service."""
        response = self.trigger(name)
        assert response.success, response.message
        return json.loads(response.message)

    def reset(self) -> None:
        """Return the simulation to rest."""
        assert self.trigger('reset').success

    def record(self, on: bool) -> SetBool.Response:
        """Call ``~/record``."""
        return self.call('record', SetBool.Request(data=on))

    def set_atomically(self, values: Mapping[str, Any]) -> SetParametersResult:
        """Set parameters in one atomic call and return the result."""
        request = SetParametersAtomically.Request(parameters=messages(values))
        return self.call('set_parameters_atomically', request).result

    def set_each(self, values: Mapping[str, Any]) -> list[SetParametersResult]:
        """Set parameters one by one (``set_parameters``) and return the results."""
        return list(self.call('set_parameters',
                              SetParameters.Request(parameters=messages(values))).results)

    def get(self, names: Iterable[str]) -> list[Any]:
        """Return the values of parameters (None for an unset or undeclared one)."""
        response = self.call('get_parameters', GetParameters.Request(names=list(names)))
        return [parameter_value_to_python(value) for value in response.values]


def messages(values: Mapping[str, Any]) -> list[Any]:
    """
    Return rcl_interfaces Parameter messages of a name -> value mapping.

    The type follows the value; an empty list gets the type of the node's parameter of that
    name (rclpy would make it a byte array).
    """
    result = []
    for name, value in values.items():
        spec = spec_of(name)
        if value == [] and spec is not None:
            parameter = Parameter(name, KIND_TYPES[spec.kind], [])
        else:
            parameter = Parameter(name, value=value)
        result.append(parameter.to_parameter_msg())
    return result


def rss_kib(pid: int) -> int:
    """Return the resident set size (VmRSS) of process ``pid`` in KiB."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise ValueError(f'no VmRSS for process {pid}')
