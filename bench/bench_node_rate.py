"""
Sustained input rate of the node through DDS with real-clock stamps, 0 messages lost.

Run: ``python bench/bench_node_rate.py [--duration 60] [--rates 2000,5000,10000,15000,20000]
[--cases all,no_mount_forces,decimation_10,best_effort] [--no-receiver] [--params-file FILE]``.

For every case the node runs as its own process (own ROS_DOMAIN_ID, localhost only):

- ``all``: everything published (``~/response`` and every ``~/mounts/<name>/force``);
- ``no_mount_forces``: ``publish.mount_forces:=false``;
- ``decimation_10``: ``publish.decimation:=10`` (every message simulated, every 10th published);
- ``best_effort``: ``publish.reliability:=best_effort`` (everything published, best effort; the
  subscriber is best effort too).

This process publishes torque (reliable, keep-last 1000) at each rate for ``--duration`` seconds,
every message stamped with its clock's ``now()`` (so every step differs by some microseconds, like
a real publisher's), in bursts paced by the wall clock. A second process subscribes to everything
the node publishes and counts it (raw subscriptions: it does not convert the messages to Python
objects, so that it takes less of the two cores from the node); with ``--no-receiver`` nothing
subscribes, which measures the node alone. A rate is sustained when the node simulated every
message sent (its ``/diagnostics`` ``messages_simulated``, none dropped: no input lost). Whether
that Python subscriber received every published response and mount force is reported too: when it
falls behind, DDS drops the oldest of its samples (keep-last 1000), which measures the subscriber
more than the node. Reported per case and rate: sent, simulated, received, the rate achieved and
the node's CPU time per message (user + system, from /proc). The machine's load average is printed
too: the figures depend on it. First, per case, the node's torque path in this process (wall and
CPU per message, no subscriber; ``--profile``: where its time goes).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
from pathlib import Path
import pstats
import signal
import subprocess
import sys
import time

from benchtools import BenchRun
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from mount_analysis.params import load_configuration
import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

REPO_ROOT = Path(__file__).resolve().parents[1]

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
DEFAULT_ENGINE = REPO_ROOT / 'config' / 'focalized_hydraulic.yaml'
CASES = {'all': [], 'no_mount_forces': ['-p', 'publish.mount_forces:=false'],
         'decimation_10': ['-p', 'publish.decimation:=10'],
         'best_effort': ['-p', 'publish.reliability:=best_effort']}
RECEIVER_QOS = {'best_effort': ReliabilityPolicy.BEST_EFFORT}  # else reliable
BURST_PERIOD_S = 0.001
SETTLE_TIMEOUT_S = 20.0
STATUS_NAME = '/mount_analysis: TRA decoupling'  # the node's /diagnostics status


def environment(domain: int) -> dict[str, str]:
    """Return the child processes' environment: their own domain, localhost only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')


def cpu_seconds(pid: int) -> float:
    """Return the CPU time (user + system, s) a process has used so far (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def node_process_id(pid: int) -> int:
    """Return the node's process id: ``pid`` itself, or its child when run under py-spy."""
    children = Path(f'/proc/{pid}/task/{pid}/children')
    listed = children.read_text().split() if children.exists() else []
    return int(listed[0]) if listed and 'py-spy' in Path(f'/proc/{pid}/cmdline').read_text() \
        else pid


def receive(mounts: list[str], reliability: str) -> int:
    """Receiver mode: count responses and mount forces until SIGINT, then print JSON."""
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy[reliability])
    rclpy.init()
    node = rclpy.create_node(f'bench_receiver_{os.getpid()}')
    counts = {'response': 0, 'mount_forces': 0}

    def count(key: str):
        def callback(_message) -> None:
            counts[key] += 1
        return callback

    subscriptions = [node.create_subscription(JointState, '/mount_analysis/response',
                                              count('response'), qos, raw=True)]
    subscriptions += [node.create_subscription(WrenchStamped,
                                               f'/mount_analysis/mounts/{name}/force',
                                               count('mount_forces'), qos, raw=True)
                      for name in mounts]
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print('ready', flush=True)
    while not stop:
        executor.spin_once(timeout_sec=0.05)
    print(json.dumps(counts), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


class Publisher:
    """This process's side: torque publisher stamping with its clock, diagnostics reader."""

    def __init__(self, domain: int) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(f'bench_rate_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.torque = self.node.create_publisher(WrenchStamped, '/torque', QOS)
        self.counters: dict[str, str] = {}
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 10)

    def _on_diagnostics(self, message: DiagnosticArray) -> None:
        for status in message.status:
            if status.name == STATUS_NAME:
                self.counters = {item.key: item.value for item in status.values}

    def simulated(self) -> int:
        """Return the node's messages_simulated from its latest /diagnostics."""
        return int(self.counters.get('messages_simulated', 0))

    def spin(self, seconds: float) -> None:
        """Spin for ``seconds``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def stream(self, rate: float, duration: float) -> tuple[int, float]:
        """Publish at ``rate`` for ``duration`` s, stamps from the clock; return (sent, s)."""
        message = WrenchStamped()
        message.header.frame_id = 'powertrain'
        clock = self.node.get_clock()
        total = int(rate * duration)
        sent = 0
        start = time.perf_counter()
        while sent < total:
            due = min(total, int((time.perf_counter() - start) * rate) + 1)
            while sent < due:
                message.header.stamp = clock.now().to_msg()
                message.wrench.torque.x = 10.0 + (sent % 100) * 0.1
                self.torque.publish(message)
                sent += 1
            time.sleep(BURST_PERIOD_S)
        return sent, time.perf_counter() - start

    def close(self) -> None:
        """Destroy the node and the context."""
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def run_case(case: str, rate: float, duration: float, path: Path, mounts: list[str],
             profile_prefix: str | None = None, with_receiver: bool = True
             ) -> dict[str, float]:
    """
    Run one node with one case's parameters at one rate; return the counts.

    Without ``with_receiver`` nothing subscribes to the node's outputs (the node alone).

    With ``profile_prefix`` the node runs under ``py-spy record --native`` (raw collapsed
    stacks to PREFIX-CASE-RATE.txt; py-spy must be installed).
    """
    domain = 150 + (os.getpid() + int(rate) // 1000 + len(case)) % 80
    env = environment(domain)
    command = [sys.executable, '-m', 'mount_analysis.ros.node', '--ros-args', '--params-file',
               str(path), '--log-level', 'warn'] + CASES[case]
    if profile_prefix:
        command = ['py-spy', 'record', '--native', '--format', 'raw', '--output',
                   f'{profile_prefix}-{case}-{rate:.0f}.txt', '--'] + command
    node = subprocess.Popen(command, env=env, start_new_session=True)
    receiver = None
    if with_receiver:
        reliability = RECEIVER_QOS.get(case, ReliabilityPolicy.RELIABLE).name
        receiver = subprocess.Popen([sys.executable, __file__, '--receive', ','.join(mounts),
                                     '--receiver-reliability', reliability],
                                    env=env, start_new_session=True, stdout=subprocess.PIPE,
                                    text=True)
    publisher = Publisher(domain)
    try:
        if receiver is not None:
            receiver.stdout.readline()
        deadline = time.monotonic() + 30.0
        while (publisher.torque.get_subscription_count() < 1 or not publisher.counters
               or publisher.node.count_subscribers('/mount_analysis/response')
               < with_receiver):
            publisher.spin(0.1)
            if time.monotonic() > deadline or node.poll() is not None:
                raise RuntimeError('the node or the receiver did not come up')
        publisher.spin(1.0)
        node_pid = node_process_id(node.pid)
        cpu_before = cpu_seconds(node_pid)
        sent, seconds = publisher.stream(rate, duration)
        settle = time.monotonic() + SETTLE_TIMEOUT_S
        while publisher.simulated() < sent and time.monotonic() < settle:
            publisher.spin(0.2)
        publisher.spin(1.5)
        node_cpu = cpu_seconds(node_pid) - cpu_before
        counters = dict(publisher.counters)
    finally:
        publisher.close()
        received = {'response': 0, 'mount_forces': 0}
        if receiver is not None:
            receiver.send_signal(signal.SIGINT)
            output = receiver.communicate(timeout=30.0)[0]
            received = json.loads(output.strip().splitlines()[-1])
        node.send_signal(signal.SIGINT)
        node.wait(timeout=30.0)
    decimation = 10 if case == 'decimation_10' else 1
    published = -(-sent // decimation)
    forces = 0 if case == 'no_mount_forces' else published * len(mounts)
    simulated = int(counters.get('messages_simulated', 0))
    return {'sent': sent, 'seconds': seconds, 'simulated': simulated,
            'dropped': int(counters.get('messages_dropped', 0)),
            'responses': received['response'], 'expected_responses': published,
            'forces': received['mount_forces'], 'expected_forces': forces,
            'node_cpu_us': node_cpu / max(simulated, 1) * 1e6,
            'ok': simulated == sent and not int(counters.get('messages_dropped', 0)),
            'received_all': not with_receiver or (received['response'] == published
                                                  and received['mount_forces'] == forces)}


def callback_costs(path: Path, count: int, profile: bool) -> dict[str, dict[str, float]]:
    """
    Print and return the node's per-message wall and CPU time (s) in-process, per case.

    Each message is stamped with the clock and goes through the node's whole torque path
    (record check, simulate, fill and publish the outputs). With ``profile``, a cProfile of
    the 'all' case: where the time of a message goes. Nothing subscribes to the outputs.
    """
    costs = {}
    from mount_analysis.ros.cdr import wrench_stamped_encoder
    from mount_analysis.ros.node import MountAnalysisNode
    from threadpoolctl import threadpool_limits

    for case, extra in CASES.items():
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=150 + os.getpid() % 80,
                   args=['--ros-args', '--params-file', str(path), '--log-level', 'warn']
                   + extra)
        node = MountAnalysisNode(context=context)
        encoder = wrench_stamped_encoder('powertrain')
        wrench = np.array([0.0, 0.0, 0.0, 10.0, 0.0, 0.0])
        clock = node.get_clock()

        def callback() -> None:
            node._simulate(encoder.encode(*divmod(clock.now().nanoseconds, 10**9), wrench))

        with threadpool_limits(limits=1):
            for _ in range(count // 10):
                callback()
            wall, cpu = time.perf_counter(), time.process_time()
            for _ in range(count):
                callback()
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            print(f'{case:>16}: node torque path in-process {wall / count * 1e6:.1f} us wall, '
                  f'{cpu / count * 1e6:.1f} us CPU per message (publishing to no subscriber)')
            costs[case] = {'wall_s': wall / count, 'cpu_s': cpu / count}
            if profile and case == 'all':
                profiler = cProfile.Profile()
                profiler.runcall(lambda: [callback() for _ in range(count)])
                pstats.Stats(profiler).sort_stats('tottime').print_stats(12)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return costs


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=60.0)
    parser.add_argument('--rates', default='2000,5000,10000,15000,20000')
    parser.add_argument('--cases', default=','.join(CASES))
    parser.add_argument('--params-file', default=str(DEFAULT_ENGINE))
    parser.add_argument('--callbacks', type=int, default=20000,
                        help='messages of the in-process cost per case (0: skip)')
    parser.add_argument('--profile', action='store_true',
                        help='cProfile the in-process torque path')
    parser.add_argument('--node-profile', metavar='PREFIX',
                        help='run the node under py-spy, stacks to PREFIX-CASE-RATE.txt')
    parser.add_argument('--no-receiver', action='store_true',
                        help='nothing subscribes to the outputs: the node alone')
    parser.add_argument('--receive', help=argparse.SUPPRESS)
    parser.add_argument('--receiver-reliability', default='RELIABLE', help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.receive is not None:
        return receive([name for name in arguments.receive.split(',') if name],
                       arguments.receiver_reliability)
    run = BenchRun(__file__)
    path = Path(arguments.params_file)
    mounts = list(load_configuration(path).system.mount_names)
    receiver = 'no subscriber' if arguments.no_receiver else 'a subscriber of every output'
    print(f'engine: {path}; {arguments.duration:g} s per rate; {receiver}; load average '
          f'{" ".join(f"{v:.2f}" for v in os.getloadavg())} on {os.cpu_count()} CPUs')
    if arguments.callbacks:
        run.figures['in_process'] = callback_costs(path, arguments.callbacks, arguments.profile)
    for case in arguments.cases.split(','):
        best = 0.0
        rates = run.figures.setdefault(case, {'rates': {}})
        for rate in [float(r) for r in arguments.rates.split(',')]:
            result = run_case(case, rate, arguments.duration, path, mounts,
                              arguments.node_profile, not arguments.no_receiver)
            print(f'{case:>16} @ {rate:7.0f}/s: sent {result["sent"]}, simulated '
                  f'{result["simulated"]} (dropped {result["dropped"]}), responses '
                  f'{result["responses"]}/{result["expected_responses"]}, forces '
                  f'{result["forces"]}/{result["expected_forces"]}; achieved '
                  f'{result["sent"] / result["seconds"]:.0f}/s; node CPU '
                  f'{result["node_cpu_us"]:.1f} us/message; '
                  f'{"0 lost" if result["ok"] else "LOST"}'
                  f'{"" if result["received_all"] else " (the subscriber fell behind)"}',
                  flush=True)
            rates['rates'][f'{rate:.0f}'] = result
            if not result['ok']:
                break
            best = rate
        print(f'{case:>16}: largest sustained rate {best:.0f} messages/s '
              f'(load average now {os.getloadavg()[0]:.2f})', flush=True)
        rates['largest_sustained_per_s'] = best
    run.figures.update(engine=str(path), duration_s=arguments.duration,
                       receiver=not arguments.no_receiver)
    run.write()
    return 0


if __name__ == '__main__':
    sys.exit(main())
