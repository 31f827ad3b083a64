"""
Torque messages lost by the node while a 64-mount parameter change is made under a 1 kHz stream.

The node runs as its own process (the built-in engine). A torque stream at 1 kHz
(``test/torque_stream.py``, reliable keep-last 1000) runs; once it flows, one
``set_parameters_atomically`` call changes the model, and the stream runs on for a few seconds
after the answer. Three runs in the same node process: the baseline (no change), 64 static
mounts (accepted: the stream switches at once and the new model is analysed off the torque
path) and 64 mounts with 16 Maxwell branches and a track each (1164 states: refused by the
time budget of a change, docs/ros_interface.md). Reported from the node's ``/diagnostics``:
messages sent, simulated, dropped and ``lost_in_transport``, and the time the change took to
be answered. Target: none lost.

Usage: ``python bench/bench_parameter_change_stream.py [--rate 1000] [--after 3]``
"""

from __future__ import annotations

import argparse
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
from test_node_change_budget import many_branched_mounts  # noqa: E402

SECOND = 1_000_000_000


def _counters(rig: HostileRig, simulated_at_least: int) -> dict[str, int]:
    values = rig.diagnostic_values(
        lambda v: int(v['messages_simulated']) >= simulated_at_least, timeout=60.0)
    return {key: int(values[key]) for key in
            ('messages_simulated', 'messages_dropped', 'lost_in_transport')}


def _run(rig: HostileRig, rate: float, start_ns: int, after_s: float,
         change: dict[str, Any] | None) -> dict[str, Any]:
    """Stream, make ``change`` once it flows, stream ``after_s`` more; return the changes."""
    before = _counters(rig, 0)
    counter = ResponseCounter(rig.client.node)
    assert rig.client.spin_until(counter.connected, 15.0)
    stream = StreamProcess(rig.domain, stream_arguments(
        rate=rate, start_ns=start_ns, step_ns=int(SECOND / rate), wait_s=20.0))
    outcome: dict[str, Any] = {'answer_s': 0.0, 'accepted': None, 'reason': ''}
    answered: list[float] = []

    def during() -> bool:
        if not answered and counter.count > 500:
            asked = time.monotonic()
            if change is not None:
                result = rig.services.set_atomically(change)
                outcome.update(accepted=result.successful, reason=result.reason)
            answered.append(time.monotonic())
            outcome['answer_s'] = answered[0] - asked
        return bool(answered) and time.monotonic() - answered[0] > after_s

    try:
        summary = drive(rig.client, stream, counter, during=during, timeout=120.0)
    finally:
        stream.close()
    after = _counters(rig, before['messages_simulated'] + summary['sent'])
    changes: dict[str, Any] = {key: after[key] - before[key] for key in after}
    changes['sent'] = summary['sent']
    changes['not_simulated'] = changes['sent'] - changes['messages_simulated']
    changes.update(outcome)
    return changes


def static_mounts(count: int = 64) -> dict[str, Any]:
    """Return a change to ``count`` mounts without branches (within the budget)."""
    values = many_branched_mounts(count, branches=0)
    for name in list(values):
        if name.endswith(('.maxwell_stiffness', '.maxwell_damping', '.track')):
            values[name] = []
    return values


def main() -> None:
    """Run the baseline and the two changes; print the losses."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--after', type=float, default=3.0,
                        help='seconds streamed after the change is answered')
    options = parser.parse_args()
    run = BenchRun(__file__)
    rig = HostileRig(75)
    rows = {}
    try:
        for k, (name, change) in enumerate((
                ('baseline, no change', None),
                ('64 static mounts', static_mounts()),
                ('64 mounts, 16 branches + track', many_branched_mounts()))):
            rows[name] = _run(rig, options.rate, (100 + 1000 * k) * SECOND, options.after,
                              change)
    finally:
        rig.close()
    print(f'stream at {options.rate:.0f} Hz during a 64-mount parameter change '
          f'({options.after:g} s streamed after the answer)')
    for name, row in rows.items():
        verdict = '' if row['accepted'] is None else \
            ('accepted' if row['accepted'] else f'refused: {row["reason"][:60]}...')
        print(f'  {name:>31}: sent {row["sent"]:,}, simulated {row["messages_simulated"]:,}, '
              f'not simulated {row["not_simulated"]}, lost_in_transport '
              f'{row["lost_in_transport"]}, answered in {row["answer_s"]:.3f} s {verdict}')
    run.figures.update(rate_hz=options.rate, after_s=options.after, runs=rows)
    run.write()


if __name__ == '__main__':
    main()
