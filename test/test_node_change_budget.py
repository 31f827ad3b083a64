"""
Parameter changes never stall the torque stream: the node as its own process, torque streaming.

A change beyond the model's cost bounds (the state budget of the parameter table, the time
budget of a change) is refused with a reason at once; an accepted one switches the stream and
analyses the new model in a worker process. Every torque message sent meanwhile is answered,
in order.
"""

from __future__ import annotations

import math
import signal
import time
from typing import Any, Iterator

from fault_utils import drive, expected_stamps, NodeServices, ResponseCounter, StreamProcess
from fault_utils import stream_arguments
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document
from mount_analysis.params import configuration_from_parameters, load_parameters_file
import pytest
from rostest_utils import CONFIG_DIR, domain_id, start_node, TestClient
from rostest_utils import wait_for_service_process

pytestmark = pytest.mark.ros

NODE = '/mount_analysis'
SECOND = 1_000_000_000


class Rig:
    """A node process, the test side connected to it and a response counter."""

    def __init__(self, offset: int, params_file: Any = None, extra: Any = ()) -> None:
        self.domain = domain_id(offset=offset)
        self.process = start_node(self.domain, params_file, extra)
        self.client = TestClient(self.domain, name=f'budget_tester{offset}')
        wait_for_service_process(self.client, f'{NODE}/get_modes', self.process)
        self.services = NodeServices(self.client, timeout=60.0)
        self.counter = ResponseCounter(self.client.node)
        assert self.client.spin_until(self.counter.connected, 15.0)

    def close(self) -> None:
        """Stop the node (it must exit cleanly) and the client."""
        try:
            assert self.process.stop(signal.SIGINT) == 0, self.process.stderr()
            assert 'Traceback' not in self.process.stderr()
        finally:
            self.client.close()
            self.process.close()


def streamed(rig: Rig, rate_hz: float, seconds: float, during: Any) -> list[int]:
    """Stream torque at ``rate_hz`` while ``during`` works; return the stamps expected back."""
    step_ns = int(round(SECOND / rate_hz))
    start = 1000 * SECOND
    stream = StreamProcess(rig.domain, stream_arguments(
        count=int(rate_hz * seconds), rate=rate_hz, start_ns=start, step_ns=step_ns))
    try:
        summary = drive(rig.client, stream, rig.counter, during=during, timeout=60.0)
    finally:
        stream.close()
    return expected_stamps(summary['sent'], start, step_ns)


def ring_mount(i: int, count: int) -> dict[str, Any]:
    """Return the rubber of mount ``b<i>`` of ``count`` on a ring around the CG."""
    angle = 2.0 * math.pi * i / count
    prefix = f'mounts.b{i}.'
    return {prefix + 'position': [0.3 * math.cos(angle), 0.2 * math.sin(angle),
                                  -0.1 + 0.002 * i],
            prefix + 'orientation_deg': [0.0, 0.0, 0.0],
            prefix + 'stiffness': [20000.0, 10000.0, 10000.0],
            prefix + 'damping': [20.0, 10.0, 10.0]}


def many_branched_mounts(count: int = 64, branches: int = 16) -> dict[str, Any]:
    """Return a model change to ``count`` mounts with ``branches`` Maxwell branches and a track."""
    values: dict[str, Any] = {'mount_names': [f'b{i}' for i in range(count)]}
    for i in range(count):
        prefix = f'mounts.b{i}.'
        values.update(ring_mount(i, count))
        values.update({
            prefix + 'maxwell_stiffness': [1000.0 * (j + 1) for j in range(branches)],
            prefix + 'maxwell_damping': [10.0 * (j + 1) for j in range(branches)],
            prefix + 'track': [4000.0, 40.0, 1.0],
        })
    return values


def bounded_branched_mounts(points: int, count: int = 64) -> dict[str, Any]:
    """
    Return a change to ``count`` mounts within the state bound, at ``analysis.points``.

    A Maxwell branch each and an inertia track with fluid mass every other one: 128 internal
    states for 64 mounts, the most the bound allows.
    """
    values: dict[str, Any] = {'mount_names': [f'b{i}' for i in range(count)],
                              'analysis.points': points}
    for i in range(count):
        prefix = f'mounts.b{i}.'
        values.update(ring_mount(i, count))
        values.update({
            prefix + 'maxwell_stiffness': [1000.0 * (1 + i % 4)],
            prefix + 'maxwell_damping': [10.0 * (1 + i % 3)],
            prefix + 'track': [4000.0, 40.0, 1.0] if i % 2 else [],
        })
    return values


class Changes:
    """Make parameter changes one after another from ``during``, then let the stream run on."""

    def __init__(self, rig: Rig, changes: list[dict[str, Any]], atomic: bool,
                 settle_s: float = 3.0) -> None:
        self.rig = rig
        self.pending = list(changes)
        self.atomic = atomic
        self.settle_s = settle_s
        self.results: list[Any] = []
        self.finished_at: float | None = None

    def __call__(self) -> bool:
        if self.pending:
            change = self.pending.pop(0)
            if self.atomic:
                self.results.append(self.rig.services.set_atomically(change))
            else:
                self.results.extend(self.rig.services.set_each(change))
            return False
        if self.finished_at is None:
            self.finished_at = time.monotonic()
        return time.monotonic() - self.finished_at > self.settle_s


@pytest.fixture()
def default_rig() -> Iterator[Rig]:
    """Start the node on the built-in engine."""
    rig = Rig(63)
    try:
        yield rig
    finally:
        rig.close()


def test_64_mounts_with_16_branches_and_a_track_each_do_not_stall_the_stream(default_rig):
    """Set in one call at 500 Hz: refused with a reason, or accepted; no message lost."""
    changes = Changes(default_rig, [many_branched_mounts()], atomic=True)
    expected = streamed(default_rig, 500.0, 12.0, changes)
    (result,) = changes.results
    assert result.successful or 'states' in result.reason, result.reason
    assert default_rig.counter.stamps == expected
    assert default_rig.services.trigger('get_modes').success


HYDRAULIC_CONFIG = CONFIG_DIR / 'focalized_hydraulic.yaml'


@pytest.fixture()
def quiet_forces_rig() -> Iterator[Rig]:
    """Start the focalized hydraulic engine without mount forces (64 topics at 500 Hz)."""
    rig = Rig(65, HYDRAULIC_CONFIG, ['-p', 'publish.mount_forces:=false'])
    try:
        yield rig
    finally:
        rig.close()


def test_a_64_mount_change_within_the_bounds_is_analysed_off_the_stream(quiet_forces_rig):
    """
    128 internal states: accepted at 400 points, refused at 10,000 naming analysis.points.

    get_modes is asked while the new model's analysis runs in its worker process; the stream
    goes on meanwhile (every message answered, in order) and the answer is the new model's.
    """
    rig = quiet_forces_rig
    answers: list[Any] = []

    def modes() -> None:
        answers.append(rig.services.document('get_modes'))

    accepted, refused = bounded_branched_mounts(400), bounded_branched_mounts(10000)
    changes = Changes(rig, [accepted, refused], atomic=True)
    steps = iter([changes, modes, changes])  # get_modes right after the accepted change

    def during() -> bool:
        step = next(steps, None)
        if step is None:
            return changes()
        step()
        return False

    expected = streamed(rig, 500.0, 60.0, during)  # stopped once during() is done
    first, second = changes.results
    assert first.successful, first.reason
    assert not second.successful
    assert second.reason.startswith('analysis.points:') and 'over the budget' in second.reason
    assert rig.counter.stamps == expected
    flat = {name: value for name, value in load_parameters_file(HYDRAULIC_CONFIG).items()
            if not name.startswith('mounts.')}
    flat.update(accepted)
    wanted = modes_document(analyse(configuration_from_parameters(flat)))
    (document,) = answers
    assert [mode['frequency_hz'] for mode in document['undamped']] == pytest.approx(
        [mode['frequency_hz'] for mode in wanted['undamped']], rel=1e-9)
    assert [mode['damping_ratio'] for mode in document['damped']] == pytest.approx(
        [mode['damping_ratio'] for mode in wanted['damped']], rel=1e-6)
