"""
Benchmark the node: torque messages per second through DDS with none lost, and step cost.

Run: ``python bench/bench_node_throughput.py [--messages 20000] [--window 200]
[--params-file FILE]``.

1. Compute per step, in this process: :meth:`Simulation.accept` with a constant step (cached
   transition) against the raw 12x18 numpy matmul it wraps and a naive step that recomputes
   the matrix exponential every time; and the node's whole torque callback (message in, state
   out, response and mount forces serialised and published to no subscriber).
2. Throughput: the node runs as its own process (own ROS_DOMAIN_ID, localhost); this process
   publishes torque messages (reliable, keep-last 1000) and receives ``~/response``, keeping at
   most ``--window`` messages in flight, and checks that every stamp comes back once and in
   order. Reports messages per second over the whole run.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from benchtools import BenchRun
import numpy as np

from geometry_msgs.msg import WrenchStamped
from mount_analysis.params import default_config_path, load_configuration
from mount_analysis.response import state_space
from mount_analysis.simulation import Simulation
from mount_analysis.zoh import zoh_discretise
from node_in_process import in_process_node
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

REPO_ROOT = Path(__file__).resolve().parents[1]

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def params_file(given: str | None) -> Path:
    """Return the engine to benchmark: the given file, the default engine or focalized."""
    if given:
        return Path(given)
    try:
        return default_config_path()
    except FileNotFoundError:
        return REPO_ROOT / 'config' / 'focalized.yaml'


def per_call_us(function, repeats: int) -> float:
    """Return the best-of-5 mean time of ``function()`` in microseconds."""
    best = float('inf')
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(repeats):
            function()
        best = min(best, (time.perf_counter() - start) / repeats)
    return best * 1e6


def compute_figures(path: Path) -> dict[str, float]:
    """Time the simulation step, its matmul, a naive expm step and the node callback."""
    config = load_configuration(path)
    simulation = Simulation(config.system.design(), config.node.frame_id)
    wrench = (0.0, 0.0, 0.0, 10.0, 0.0, 0.0)
    clock = {'ns': 1}

    def accept():
        clock['ns'] += 1_000_000
        simulation.accept(clock['ns'], 'powertrain', wrench)

    matrix = simulation.transition(1_000_000)
    vector = np.zeros(18)
    matrices = config.system.matrices()
    system, inputs = state_space(matrices.M, matrices.K, matrices.C)
    figures = {
        'accept_us': per_call_us(accept, 20000),
        'matmul_us': per_call_us(lambda: matrix @ vector, 20000),
        'naive_expm_step_us': per_call_us(
            lambda: zoh_discretise(system, inputs, 1e-3)[0] @ vector[:12], 300),
    }
    figures['callback_us'] = callback_us(path)
    return figures


def callback_us(path: Path) -> float:
    """Time the node's torque callback in-process (publishing to no subscriber)."""
    with in_process_node(path, domain_offset=50) as (_, feed):
        return per_call_us(feed, 5000)


def cpu_seconds(pid: int) -> float:
    """Return the CPU time (user + system, s) a process has used so far (Linux /proc)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def throughput(path: Path, messages: int, window: int) -> dict[str, float]:
    """Run the node as a process and measure closed-loop messages per second."""
    domain = 1 + os.getpid() % 100
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    process = subprocess.Popen(
        [sys.executable, '-m', 'mount_analysis.ros.node', '--ros-args', '--params-file', str(path),
         '--log-level', 'warn'], env=env, start_new_session=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node(f'bench_{os.getpid()}', context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received: list[int] = []

    def on_response(message: JointState) -> None:
        received.append(message.header.stamp.sec * 10**9 + message.header.stamp.nanosec)

    publisher = node.create_publisher(WrenchStamped, '/torque', QOS)
    subscription = node.create_subscription(JointState, '/mount_analysis/response',
                                            on_response, QOS)
    try:
        deadline = time.monotonic() + 30.0
        while (publisher.get_subscription_count() == 0
               or subscription.get_publisher_count() == 0):
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline or process.poll() is not None:
                raise RuntimeError('the node did not come up')
        executor.spin_once(timeout_sec=0.5)
        cpu_before = cpu_seconds(process.pid)
        message = WrenchStamped()
        message.header.frame_id = 'powertrain'
        base = 10**9
        sent = 0
        start = time.perf_counter()
        deadline = time.monotonic() + 120.0
        while len(received) < messages and time.monotonic() < deadline:
            while sent < messages and sent - len(received) < window:
                stamp = base + sent * 1_000_000
                message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 10**9)
                message.wrench.torque.x = 10.0 * np.sin(sent * 0.25)
                publisher.publish(message)
                sent += 1
            executor.spin_once(timeout_sec=0.01)
        elapsed = time.perf_counter() - start
        node_cpu = cpu_seconds(process.pid) - cpu_before
        expected = [base + k * 1_000_000 for k in range(messages)]
        return {'messages': messages, 'received': len(received),
                'in_order_none_lost': received == expected,
                'messages_per_s': len(received) / elapsed, 'seconds': elapsed,
                'node_cpu_us_per_message': node_cpu / max(len(received), 1) * 1e6}
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        process.send_signal(signal.SIGINT)
        process.wait(timeout=15.0)


def main() -> int:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--messages', type=int, default=20000)
    parser.add_argument('--window', type=int, default=200)
    parser.add_argument('--params-file')
    arguments = parser.parse_args()
    run = BenchRun(__file__)
    path = params_file(arguments.params_file)
    print(f'engine: {path}')
    figures = compute_figures(path)
    print(f'compute per step: Simulation.accept {figures["accept_us"]:.2f} us '
          f'(raw 12x18 matmul {figures["matmul_us"]:.2f} us, ratio '
          f'{figures["accept_us"] / figures["matmul_us"]:.1f}; naive expm per step '
          f'{figures["naive_expm_step_us"]:.1f} us, '
          f'{figures["naive_expm_step_us"] / figures["accept_us"]:.0f}x slower)')
    print(f'node torque callback (simulate + fill + publish response and '
          f'mount forces): {figures["callback_us"]:.1f} us')
    result = throughput(path, arguments.messages, arguments.window)
    print(f'DDS loopback, reliable, window {arguments.window}: {result["received"]} of '
          f'{result["messages"]} responses in {result["seconds"]:.2f} s = '
          f'{result["messages_per_s"]:.0f} msgs/s; every stamp back once and in order: '
          f'{result["in_order_none_lost"]}; node CPU {result["node_cpu_us_per_message"]:.0f} us '
          'per message')
    run.figures.update(figures, dds=result, engine=str(path))
    run.write()
    return 0 if result['in_order_none_lost'] else 1


if __name__ == '__main__':
    sys.exit(main())
