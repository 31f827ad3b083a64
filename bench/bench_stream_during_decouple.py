"""
Torque messages lost by the node while ``~/decouple`` runs under a 2 kHz stream.

The node runs as its own process (the focalized hydraulic engine) with a decouple of every
position, orientation, stiffness and damping component of its four mounts (48 variables,
several seconds).  A torque stream at 2 kHz (``test/torque_stream.py``, reliable keep-last
1000) runs; once it flows, ``~/decouple`` is called, and the stream is stopped when the answer
is there.  Reported from the node's ``/diagnostics``: messages sent, simulated, dropped and
``lost_in_transport`` (publication sequence gaps).  The baseline, in the same run and the same
node process, is a stream of the same length without a decouple.

Usage: ``python bench/bench_stream_during_decouple.py [--rate 2000]``
"""

from __future__ import annotations

import argparse
from pathlib import Path
import sys
import time

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / 'test'))

from benchtools import BenchRun  # noqa: E402
from fault_utils import drive, NODE, ResponseCounter, StreamProcess  # noqa: E402
from fault_utils import stream_arguments  # noqa: E402
from hostile_utils import decouple_variables, HostileRig  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

SECOND = 1_000_000_000
FIELDS = ('position', 'orientation_deg', 'stiffness', 'damping')


def _counters(rig: HostileRig, simulated_at_least: int) -> dict[str, int]:
    values = rig.diagnostic_values(
        lambda v: int(v['messages_simulated']) >= simulated_at_least, timeout=20.0)
    return {key: int(values[key]) for key in
            ('messages_simulated', 'messages_dropped', 'lost_in_transport')}


def _run(rig: HostileRig, rate: float, start_ns: int, duration_s: float,
         decouple: bool) -> dict[str, float]:
    """Stream for ``duration_s`` (or for the decouple); return the counter changes."""
    before = _counters(rig, 0)
    counter = ResponseCounter(rig.client.node)
    assert rig.client.spin_until(counter.connected, 15.0)
    stream = StreamProcess(rig.domain, stream_arguments(rate=rate, start_ns=start_ns,
                                                        duration=duration_s, wait_s=20.0))
    answer, seconds = None, 0.0
    try:
        if decouple:
            client = rig.client.node.create_client(Trigger, f'{NODE}/decouple')
            assert client.wait_for_service(timeout_sec=10.0)
            asked = []

            def during() -> bool:
                nonlocal answer
                if answer is None and counter.count > 500:
                    asked.append(time.monotonic())
                    answer = client.call_async(Trigger.Request())
                return answer is not None and answer.done()

            summary = drive(rig.client, stream, counter, during=during, timeout=300.0)
            seconds = time.monotonic() - asked[0]
        else:
            summary = drive(rig.client, stream, counter, timeout=60.0)
    finally:
        stream.close()
    after = _counters(rig, before['messages_simulated'] + summary['sent'])
    changes = {key: after[key] - before[key] for key in after}
    changes['sent'] = summary['sent']
    changes['decouple_s'] = seconds
    changes['answered'] = answer is not None and answer.done()
    return changes


def main() -> None:
    """Run the baseline and the decouple stream; print the losses."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=2000.0)
    parser.add_argument('--quick', action='store_true', help='positions only (12 variables)')
    options = parser.parse_args()
    run = BenchRun(__file__)
    fields = ('position',) if options.quick else FIELDS
    variables = decouple_variables(fields)
    argument = '[' + ','.join(f'"{v}"' for v in variables) + ']'
    rig = HostileRig(70, ['-p', f'decouple.variables:={argument}'])
    try:
        during = _run(rig, options.rate, 100 * SECOND, 0.0, decouple=True)
        baseline = _run(rig, options.rate, 10_000 * SECOND,
                        max(during['sent'] / options.rate, 1.0), decouple=False)
    finally:
        rig.close()
    print(f'stream at {options.rate:.0f} Hz during ~/decouple ({len(variables)} variables, '
          f'{during["decouple_s"]:.1f} s, answered: {during["answered"]})')
    for name, row in (('baseline, no decouple', baseline), ('during decouple', during)):
        lost = row['sent'] - row['messages_simulated']
        print(f'  {name:>22}: sent {row["sent"]:,}, simulated {row["messages_simulated"]:,}, '
              f'dropped {row["messages_dropped"]}, lost_in_transport '
              f'{row["lost_in_transport"]}, not simulated {lost}')
    run.figures.update(rate_hz=options.rate, variables=len(variables), during=during,
                       baseline=baseline)
    run.write()


if __name__ == '__main__':
    main()
