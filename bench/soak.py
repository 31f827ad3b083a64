"""
Soak the node: stream torque at the sustainable rate for a while and watch memory and drops.

Run: ``python bench/soak.py [--duration 600] [--rate 2000] [--sample-s 5] [--params-file FILE]
[--record PATH] [--json]``.

The node runs as its own process (``python -m mount_analysis.ros.node``, own ROS_DOMAIN_ID,
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: loopback only); ``test/torque_stream.py`` publishes
reliable torque messages at ``--rate`` for ``--duration`` seconds in another process, and this
process counts ``~/response`` (stamps checked for order, gaps and repeats) and samples the
node's resident memory (VmRSS of /proc/PID/status) every ``--sample-s`` seconds. Everything
stops by itself: the stream after ``--duration``, the whole run at ``--duration`` + 120 s at
the latest. The report gives the memory growth (median of the first minute against the
median of the last minute, MB and %), the messages sent, received, lost and dropped by the
node, and the rate achieved. Exit status 0 when nothing was lost and the node ended cleanly.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
from pathlib import Path
import signal
import statistics
import struct
import sys
import time
import types
from typing import Any

from benchtools import BenchRun
from sensor_msgs.msg import JointState

REPO_ROOT = Path(__file__).resolve().parents[1]
TEST_DIR = REPO_ROOT / 'test'


def load_test_helper(name: str) -> types.ModuleType:
    """Load one of the test suite's helper modules (test/NAME.py) under its own name."""
    spec = importlib.util.spec_from_file_location(name, TEST_DIR / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # fault_utils imports rostest_utils by this name
    spec.loader.exec_module(module)
    return module


rostest_utils = load_test_helper('rostest_utils')
fault_utils = load_test_helper('fault_utils')
DiagnosticsWatcher, KEEP_ALL = fault_utils.DiagnosticsWatcher, fault_utils.KEEP_ALL
NANOSECONDS, rss_kib = fault_utils.NANOSECONDS, fault_utils.rss_kib
StreamProcess, stream_arguments = fault_utils.StreamProcess, fault_utils.stream_arguments
SUSTAINABLE_RATE_HZ = fault_utils.SUSTAINABLE_RATE_HZ
start_node, TestClient = rostest_utils.start_node, rostest_utils.TestClient
wait_for_service_process = rostest_utils.wait_for_service_process

START_NS = 1000 * NANOSECONDS
STEP_NS = 1_000_000
GRACE_S = 120.0


class StampChecker:
    """Count responses and check that their stamps are the stream's, in order, none missing."""

    def __init__(self) -> None:
        self.count = 0
        self.gaps = 0
        self.missing = 0
        self.repeats = 0
        self.last: int | None = None

    def __call__(self, data: bytes) -> None:
        """Take one raw (CDR) JointState."""
        sec, nanosec = struct.unpack_from('<iI', data, 4)
        stamp = sec * NANOSECONDS + nanosec
        self.count += 1
        expected = START_NS if self.last is None else self.last + STEP_NS
        if stamp == expected:
            self.last = stamp
        elif self.last is not None and stamp <= self.last:
            self.repeats += 1
        else:
            self.gaps += 1
            self.missing += (stamp - expected) // STEP_NS
            self.last = stamp


def parse(arguments: list[str] | None = None) -> argparse.Namespace:
    """Return the command-line options."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--duration', type=float, default=600.0, help='seconds to stream')
    parser.add_argument('--rate', type=float, default=SUSTAINABLE_RATE_HZ,
                        help='torque messages per second')
    parser.add_argument('--sample-s', type=float, default=5.0, help='RSS sampling period')
    parser.add_argument('--params-file', help='engine parameters (default: built-in engine)')
    parser.add_argument('--record', help='record.path for the node (default: no recording)')
    parser.add_argument('--json', action='store_true', help='print the report as JSON')
    return parser.parse_args(arguments)


def memory_growth(samples: list[tuple[float, int]], window_s: float = 60.0) -> dict[str, float]:
    """
    Return the first- and last-window median RSS (MB), the growth (MB, %), per-minute medians.

    The windows are the first and last minute, or the first and last quarter of a shorter
    run; the first window starts after the first sample (start-up).
    """
    if len(samples) < 2:
        return {}
    start, end = samples[0][0], samples[-1][0]
    window = min(window_s, (end - start) / 4.0)
    first = [kib for t, kib in samples if t <= start + window]
    last = [kib for t, kib in samples if t >= end - window]
    first_mb = statistics.median(first) / 1024.0
    last_mb = statistics.median(last) / 1024.0
    minutes = {}
    for t, kib in samples:
        minutes.setdefault(int((t - start) // 60.0), []).append(kib)
    return {'first_window_median_mb': first_mb, 'last_window_median_mb': last_mb,
            'per_minute_median_mb': [round(statistics.median(v) / 1024.0, 2)
                                     for _, v in sorted(minutes.items())],
            'growth_mb': last_mb - first_mb, 'growth_percent': 100.0 * (last_mb / first_mb - 1),
            'min_mb': min(kib for _, kib in samples) / 1024.0,
            'max_mb': max(kib for _, kib in samples) / 1024.0, 'window_s': window}


def soak(options: argparse.Namespace) -> dict[str, Any]:
    """Run the soak and return the report."""
    domain = 1 + (os.getpid() + 37) % 100
    extra = ['-p', f'record.path:={options.record}'] if options.record else []
    node = start_node(domain, options.params_file, extra)
    client = TestClient(domain, name='soak')
    stream = None
    samples: list[tuple[float, int]] = []
    checker = StampChecker()
    report: dict[str, Any] = {'duration_s': options.duration, 'rate_hz': options.rate}
    try:
        wait_for_service_process(client, '/mount_analysis/get_modes', node)
        diagnostics = DiagnosticsWatcher(client.node)
        subscription = client.node.create_subscription(
            JointState, '/mount_analysis/response', checker, KEEP_ALL, raw=True)
        if not client.spin_until(lambda: subscription.get_publisher_count() > 0, 20.0):
            raise RuntimeError('the node response topic did not connect')
        stream = StreamProcess(domain, stream_arguments(
            rate=options.rate, duration=options.duration, start_ns=START_NS, step_ns=STEP_NS))
        began = time.monotonic()
        deadline = began + options.duration + GRACE_S
        next_sample = began
        while not stream.done and time.monotonic() < deadline:
            if time.monotonic() >= next_sample:
                samples.append((time.monotonic() - began, rss_kib(node.process.pid)))
                next_sample += options.sample_s
            client.spin_for(0.2)
            if node.returncode is not None:
                raise RuntimeError(f'the node exited:\n{node.stderr()[-2000:]}')
        stream.stop()
        summary = stream.summary(timeout=30.0)
        client.spin_until(lambda: checker.count >= summary['sent'], 20.0)
        client.spin_for(0.5)
        samples.append((time.monotonic() - began, rss_kib(node.process.pid)))
        counters = {key: int(value) for key, value in diagnostics.next(client).items()
                    if key.startswith('messages_')}
        report.update({
            'sent': summary['sent'], 'received': checker.count,
            'lost': summary['sent'] - checker.count, 'gaps': checker.gaps,
            'repeats': checker.repeats, 'publish_seconds': summary['seconds'],
            'rate_achieved_hz': summary['rate_hz'],
            'node_simulated': counters['messages_simulated'],
            'node_dropped': counters['messages_dropped'],
            'memory': memory_growth(samples), 'rss_samples': len(samples)})
    finally:
        if stream is not None:
            stream.close()
        client.close()
        try:
            report['node_exit_code'] = node.stop(signal.SIGINT)
        except Exception as error:  # noqa: B902 - report, then clean up
            report['node_exit_code'] = f'{type(error).__name__}: {error}'
        report['node_traceback'] = 'Traceback' in node.stderr()
        node.close()
    return report


def print_report(report: dict[str, Any]) -> None:
    """Print the report in words."""
    memory = report['memory']
    print(f'soak: {report["duration_s"]:.0f} s at {report["rate_hz"]:.0f} msgs/s requested, '
          f'{report["rate_achieved_hz"]:.1f} msgs/s achieved')
    print(f'messages: sent {report["sent"]}, received {report["received"]}, lost '
          f'{report["lost"]} (gaps {report["gaps"]}, repeats {report["repeats"]}); node '
          f'simulated {report["node_simulated"]}, dropped {report["node_dropped"]}')
    print(f'node RSS: first {memory["window_s"]:.0f} s median '
          f'{memory["first_window_median_mb"]:.2f} MB, last {memory["window_s"]:.0f} s '
          f'median {memory["last_window_median_mb"]:.2f} MB: growth '
          f'{memory["growth_mb"]:+.2f} MB ({memory["growth_percent"]:+.2f} %); min '
          f'{memory["min_mb"]:.2f} MB, max {memory["max_mb"]:.2f} MB over '
          f'{report["rss_samples"]} samples')
    print(f'node RSS median per minute (MB): {memory["per_minute_median_mb"]}')
    print(f'node exit code {report["node_exit_code"]}, traceback: {report["node_traceback"]}')


def main(arguments: list[str] | None = None) -> int:
    """Run the soak, print the report; 0 when nothing was lost and the node ended cleanly."""
    options = parse(arguments)
    run = BenchRun(__file__)
    report = soak(options)
    run.figures.update(report)
    run.write()
    if options.json:
        print(json.dumps(report, indent=2))
    else:
        print_report(report)
    clean = (report['lost'] == 0 and report['node_dropped'] == 0
             and report['node_exit_code'] == 0 and not report['node_traceback'])
    return 0 if clean else 1


if __name__ == '__main__':
    sys.exit(main())
