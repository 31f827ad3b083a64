"""
Torque messages lost by the node while a 64-mount parameter change is made under a 1 kHz stream.

The node runs as its own process (the focalized hydraulic engine, ``publish.mount_forces``
false: 64 mount-force topics at 1 kHz are a steady load of 64,000 messages/s, beyond what
this bench is about; bench_node_rate.py measures the steady rates). A torque stream at 1 kHz
(``test/torque_stream.py``, reliable keep-last 1000) runs; once it flows, one
``set_parameters_atomically`` call changes the model, and the stream runs on for a few seconds
after the answer. Three runs in the same node process, one after the other:

- the baseline: the same stream without a change;
- 64 mounts, each with a Maxwell branch and every other one an inertia track with fluid mass
  (128 internal states, the most the parameter bounds allow), ``analysis.points`` 400:
  accepted (the stream switches at once, the analysis runs in a worker process);
- the same 64 mounts with ``analysis.points`` 10000: refused by the analysis budget of a
  change (docs/ros_interface.md, "Cost of a parameter change").

Reported: messages sent, simulated (the node's ``/diagnostics``), not simulated, dropped and
``lost_in_transport``; the longest gap between two responses arriving at the test side (what
a stall of the node's executor shows as); how long the change took to be answered and the
first ``~/get_modes`` after it. Target: none lost.

Usage: ``python bench/bench_parameter_change_stream.py [--rate 1000] [--after 3]``
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time
from typing import Any

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / 'test'))

from benchtools import BenchRun  # noqa: E402
from fault_utils import drive, ResponseCounter, StreamProcess  # noqa: E402
from fault_utils import stream_arguments  # noqa: E402
from hostile_utils import HostileRig  # noqa: E402
from test_node_change_budget import bounded_branched_mounts  # noqa: E402

SECOND = 1_000_000_000
MOUNTS = 64


class TimedResponses(ResponseCounter):
    """A response counter that also keeps when each response arrived."""

    def __init__(self, node: Any) -> None:
        super().__init__(node)
        self.arrivals: list[float] = []

    def _on_message(self, data: bytes) -> None:
        super()._on_message(data)
        self.arrivals.append(time.monotonic())

    def longest_gap_s(self) -> float:
        """Return the longest time between two consecutive responses."""
        return max((b - a for a, b in zip(self.arrivals, self.arrivals[1:])), default=0.0)


def _counters(rig: HostileRig, simulated_at_least: int) -> dict[str, int]:
    values = rig.diagnostic_values(
        lambda v: int(v.get('messages_simulated', -1)) >= simulated_at_least, timeout=60.0)
    return {'messages_simulated': int(values['messages_simulated']),
            'dropped': int(values['messages_dropped']),
            'lost_in_transport': int(values['lost_in_transport'])}


def _run(rig: HostileRig, rate: float, start_ns: int, after_s: float,
         change: dict[str, Any] | None) -> dict[str, Any]:
    """Stream, make ``change`` once it flows, stream ``after_s`` more; return the figures."""
    before = _counters(rig, 0)
    counter = TimedResponses(rig.client.node)
    assert rig.client.spin_until(counter.connected, 15.0)
    stream = StreamProcess(rig.domain, stream_arguments(
        rate=rate, start_ns=start_ns, step_ns=int(SECOND / rate), wait_s=20.0))
    outcome: dict[str, Any] = {'answer_s': 0.0, 'get_modes_s': 0.0, 'accepted': None,
                               'reason': ''}
    answered: list[float] = []

    def during() -> bool:
        if not answered and counter.count > 1000:
            asked = time.monotonic()
            if change is not None:
                result = rig.services.set_atomically(change)
                outcome.update(accepted=result.successful, reason=result.reason)
            answered.append(time.monotonic())
            outcome['answer_s'] = answered[0] - asked
            if change is not None:
                assert rig.services.trigger('get_modes').success
                outcome['get_modes_s'] = time.monotonic() - answered[0]
        return bool(answered) and time.monotonic() - answered[0] > after_s

    try:
        summary = drive(rig.client, stream, counter, during=during, timeout=120.0)
    finally:
        stream.close()
    after = _counters(rig, before['messages_simulated'] + summary['sent'])
    figures: dict[str, Any] = {key: after[key] - before[key] for key in after}
    figures['sent'] = summary['sent']
    figures['answered'] = counter.count
    figures['not_simulated'] = figures['sent'] - figures['messages_simulated']
    figures['longest_gap_s'] = counter.longest_gap_s()
    figures.update(outcome)
    rig.client.node.destroy_subscription(counter.subscription)
    return figures


def main() -> None:
    """Run the baseline and the two changes; print the losses."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--after', type=float, default=3.0,
                        help='seconds streamed after the change is answered')
    options = parser.parse_args()
    run = BenchRun(__file__)
    print(f'load average before: {" ".join(f"{v:.2f}" for v in os.getloadavg())}', flush=True)
    rig = HostileRig(75, extra=['-p', 'publish.mount_forces:=false'])
    rows = {}
    try:
        for k, (name, change) in enumerate((
                ('baseline, no change', None),
                (f'{MOUNTS} mounts, 128 states, 400 points', bounded_branched_mounts(400)),
                (f'{MOUNTS} mounts, 128 states, 10000 points', bounded_branched_mounts(10000)))):
            print(f'{name} ...', flush=True)
            rows[name] = _run(rig, options.rate, (100 + 1000 * k) * SECOND, options.after,
                              change)
    finally:
        rig.close()
    print(f'stream at {options.rate:.0f} Hz during a {MOUNTS}-mount parameter change '
          f'({options.after:g} s streamed after the answer)')
    for name, row in rows.items():
        verdict = '' if row['accepted'] is None else \
            ('accepted' if row['accepted'] else f'refused: {row["reason"][:70]}...')
        print(f'  {name:>36}: sent {row["sent"]:,}, answered {row["answered"]:,}, not '
              f'simulated {row["not_simulated"]}, dropped {row["dropped"]}, '
              f'lost_in_transport {row["lost_in_transport"]}, longest gap '
              f'{1000 * row["longest_gap_s"]:.0f} ms, change answered in '
              f'{row["answer_s"]:.3f} s, get_modes after it {row["get_modes_s"]:.3f} s '
              f'{verdict}')
    print(f'load average after: {" ".join(f"{v:.2f}" for v in os.getloadavg())}')
    run.figures.update(rate_hz=options.rate, after_s=options.after, runs=rows)
    run.write()


if __name__ == '__main__':
    main()
