"""The torque path's warning throttle: the first message of a kind, then one per period."""

from __future__ import annotations

from mount_analysis.ros.throttle import Throttle


def test_first_message_then_one_per_period_per_kind() -> None:
    now = [100.0]
    throttle = Throttle(5.0, clock=lambda: now[0])
    assert throttle.due('frame_mismatch')
    assert not throttle.due('frame_mismatch')
    assert throttle.due('non_finite')  # another kind has its own period
    now[0] += 4.999
    assert not throttle.due('frame_mismatch')
    now[0] += 0.002
    assert throttle.due('frame_mismatch')
    assert not throttle.due('frame_mismatch')
    assert throttle.due('non_finite')  # 5.001 s after its first
    assert not throttle.due('non_finite')


def test_a_suppressed_message_does_not_extend_the_period() -> None:
    now = [0.0]
    throttle = Throttle(1.0, clock=lambda: now[0])
    results = []
    for _ in range(25):
        results.append(throttle.due('lost'))
        now[0] += 0.125
    assert [i for i, due in enumerate(results) if due] == [0, 8, 16, 24]
