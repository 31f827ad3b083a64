"""
A hypothesis state machine drives the node's model with hostile interleavings.

The node here is the real :class:`~mount_analysis.ros.node.MountAnalysisNode`, created in this
process on a context of its own and driven through its callbacks directly (parameter changes
with ``set_parameters_atomically``, which runs the node's validation and apply callbacks;
torque messages through the same per-message path the subscription calls; ``~/reset``,
``~/record`` and ``~/get_modes`` / ``~/get_tra_status`` through their service callbacks),
not spun as a ROS process: thousands of steps in seconds, every one checked.

Rules: valid and invalid parameter changes, torque messages with random stamps (far future,
jumps back, negative seconds, unnormalised nanoseconds, NaN), resets, recording on and off.
After every step: the model is the last accepted one, the state is finite, and the services
answer strict JSON (no NaN or Infinity tokens).
"""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path
import tempfile
from typing import Any

from geometry_msgs.msg import WrenchStamped
from hypothesis import HealthCheck, settings, strategies as st
from hypothesis.stateful import invariant, rule, RuleBasedStateMachine
from hostile_utils import isolated_context
from mount_analysis.ros.node import MountAnalysisNode
import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from std_srvs.srv import SetBool, Trigger

pytestmark = pytest.mark.ros

VALID_CHANGES = {
    'body.mass': st.floats(20.0, 400.0),
    'tra.tolerance': st.floats(1e-4, 0.5),
    'stream.time_jump_reset_s': st.floats(1e-3, 100.0),
    'damping.model': st.sampled_from(['mount', 'none']),
    'record.path': st.sampled_from(['', 'a.mcap', 'runs/', 'deep/er/b']),
}
INVALID_CHANGES = {
    'body.mass': st.sampled_from([-1.0, 0.0, math.nan, math.inf]),
    'tra.tolerance': st.sampled_from([0.0, 1.0, -0.5, math.nan]),
    'stream.time_jump_reset_s': st.sampled_from([0.0, -1.0, math.nan, math.inf]),
    'damping.model': st.sampled_from(['bogus', '']),
    'record.path': st.sampled_from(['../x.mcap', '/etc/passwd', 'a/../../b']),
}
SECOND = 1_000_000_000


def _strict(text: str) -> Any:
    def refuse(token: str) -> Any:
        raise ValueError(f'not strict JSON: {token}')

    return json.loads(text, parse_constant=refuse)


def _call(node: MountAnalysisNode, name: str, request: Any, response: Any) -> Any:
    """
    Answer one request of the node's service ``name`` in this thread (as the executor).

    The awaiting services (``~/get_modes``, ``~/get_tra_status``) are coroutines; without an
    executor the node analyses a new model where it is asked for, so they finish at once.
    """
    answer = node._services_by_name[name].callback(request, response)
    if not inspect.iscoroutine(answer):
        return answer
    try:
        answer.send(None)
    except StopIteration as finished:
        return finished.value
    answer.close()
    raise AssertionError(f'~/{name} waited for an analysis although no executor runs one')


class NodeModel(RuleBasedStateMachine):
    """The node's parameters, simulation, recording and services under random steps."""

    def __init__(self) -> None:
        super().__init__()
        self.directory = tempfile.TemporaryDirectory(prefix='hostile_state_')
        self.context = isolated_context(80)
        self.node = MountAnalysisNode(context=self.context, parameter_overrides=[
            Parameter('record.directory', value=self.directory.name)])
        self.expected = {name: self.node.get_parameter(name).value for name in VALID_CHANGES}
        self.sequence = 0

    def teardown(self) -> None:
        """Destroy the node (closing any recording) and its context."""
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
        self.directory.cleanup()

    @rule(data=st.data(), name=st.sampled_from(sorted(VALID_CHANGES)))
    def valid_change(self, data: Any, name: str) -> None:
        """Make a change within the rules: it is accepted and becomes the model."""
        value = data.draw(VALID_CHANGES[name])
        result = self.node.set_parameters_atomically([Parameter(name, value=value)])
        assert result.successful, result.reason
        self.expected[name] = value

    @rule(data=st.data(), name=st.sampled_from(sorted(INVALID_CHANGES)))
    def invalid_change(self, data: Any, name: str) -> None:
        """Make a change against the rules: it is refused, naming the parameter."""
        value = data.draw(INVALID_CHANGES[name])
        result = self.node.set_parameters_atomically([Parameter(name, value=value)])
        assert not result.successful and name in result.reason, (value, result.reason)

    @rule(sec=st.one_of(st.integers(-5, 5), st.integers(0, 2 ** 31 - 1)),
          nanosec=st.one_of(st.integers(0, SECOND - 1), st.integers(SECOND, 2 ** 32 - 1)),
          torque=st.one_of(st.floats(-1e3, 1e3), st.sampled_from([math.nan, math.inf])),
          frame=st.sampled_from(['', 'powertrain', 'elsewhere']))
    def torque(self, sec: int, nanosec: int, torque: float, frame: str) -> None:
        """Send any torque message: simulated or dropped and counted, never raised."""
        message = WrenchStamped()
        message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
        message.header.frame_id = frame
        message.wrench.torque.x = torque
        simulation = self.node._simulation
        before = simulation.simulated + simulation.dropped_total
        self.sequence += 1
        self.node._take(serialize_message(message),  # the raw subscription's bytes
                        {'publication_sequence_number': self.sequence})
        assert simulation.simulated + simulation.dropped_total == before + 1
        assert simulation.dropped['failed'] == 0

    @rule()
    def reset(self) -> None:
        """Reset: ~/reset always succeeds."""
        assert _call(self.node, 'reset', Trigger.Request(), Trigger.Response()).success

    @rule(on=st.booleans())
    def record(self, on: bool) -> None:
        """Toggle ~/record: a start goes to a new file under record.directory."""
        answer = _call(self.node, 'record', SetBool.Request(data=on), SetBool.Response())
        if on and answer.success:
            path = Path(answer.message.removeprefix('recording to '))
            assert path.is_file() and Path(self.directory.name) in path.parents

    @invariant()
    def model_is_the_last_accepted_one(self) -> None:
        """Check that the parameters and the configuration are the last accepted values."""
        for name, value in self.expected.items():
            assert self.node.get_parameter(name).value == value, name
        config = self.node.configuration
        assert config.system.body.mass == self.expected['body.mass']
        assert config.settings.tolerance == self.expected['tra.tolerance']
        assert config.node.stream.time_jump_reset_s == self.expected['stream.time_jump_reset_s']
        assert config.node.record.path == self.expected['record.path']

    @invariant()
    def state_is_finite(self) -> None:
        """Check that the simulation state and the held force stay finite."""
        simulation = self.node._simulation
        assert np.isfinite(simulation.state).all() and np.isfinite(simulation.held_force).all()

    @invariant()
    def services_answer_strict_json(self) -> None:
        """Check that ~/get_modes and ~/get_tra_status answer strict JSON documents."""
        modes = _call(self.node, 'get_modes', Trigger.Request(), Trigger.Response())
        status = _call(self.node, 'get_tra_status', Trigger.Request(), Trigger.Response())
        assert modes.success and status.success
        assert _strict(modes.message)['schema'] == 'mount_analysis/modes/1'
        assert _strict(status.message)['schema'] == 'mount_analysis/tra/1'


NodeModel.TestCase.settings = settings(
    max_examples=15, stateful_step_count=25, deadline=None,
    suppress_health_check=[HealthCheck.too_slow])
test_node_model = NodeModel.TestCase


def test_a_message_whose_processing_fails_is_dropped_and_counted(monkeypatch):
    """An error in the per-message path drops that message (failed), not the node."""
    context = isolated_context(81)
    try:
        node = MountAnalysisNode(context=context)
        message = WrenchStamped()
        message.header.stamp.sec = 1

        def broken(*args: Any) -> None:
            raise RuntimeError('broken on purpose')

        monkeypatch.setattr(node._simulation, 'accept', broken)
        node._take(serialize_message(message), {'publication_sequence_number': 1})
        assert node._simulation.dropped['failed'] == 1
        monkeypatch.undo()
        message.header.stamp.sec = 2
        node._take(serialize_message(message), {'publication_sequence_number': 2})
        assert node._simulation.simulated == 1
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
