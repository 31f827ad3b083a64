"""
The README demo: the node on the built-in engine, driven by the torque source.

``python -m mount_analysis.ros.demo`` (or ``bash scripts/demo.sh``):

1. starts ``mount_analysis.ros.node`` as a child process (its own ROS_DOMAIN_ID, discovery limited
   to localhost) on the built-in engine, or on ``--params-file``;
2. runs ``mount_analysis.ros.torque_source`` against it: the engine-order torque of the idling
   engine (default 800 rpm, 6 cylinders: 3rd order, 40 Hz);
3. records ``~/response`` and the first mount's force and prints peak roll angle and peak force;
4. asks ``~/get_modes`` and ``~/get_tra_status`` through :mod:`mount_analysis.ros.client` and
   prints the modes table and the TRA status;
5. writes the response to ``OUT/demo_response.csv`` and the node's log to ``OUT/demo_node.log``,
   then stops the node with SIGINT.
"""

from __future__ import annotations

import argparse
import csv
import os
from pathlib import Path
import signal
import subprocess
import sys
import time
from typing import Any, Mapping

from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from mount_analysis.output import tables
from mount_analysis.ros.client import MountAnalysisClient, MountAnalysisClientError
from mount_analysis.simulation import header_stamp_ns
from mount_analysis.topic_table import NODE_TOPICS

TARGET = '/mount_analysis'
STARTUP_TIMEOUT_S = 20.0
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
# The largest domain id for which Fast DDS's port numbers stay valid.
MAX_DOMAIN_ID = 232


class DemoError(RuntimeError):
    """The demo cannot go on; the text says why."""


def ros_domain_id(text: str) -> int:
    """Parse a ROS_DOMAIN_ID (an ``argparse`` type): Fast DDS derives its ports from it."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise argparse.ArgumentTypeError(f'must be 0 to {MAX_DOMAIN_ID}, got {value}')
    return value


def demo_domain(requested: int | None, environment: Mapping[str, str]) -> int:
    """
    Return the demo's ROS_DOMAIN_ID: ``--domain-id``, else ``ROS_DOMAIN_ID``, else a free one.

    Raises
    ------
    DemoError
        When ``ROS_DOMAIN_ID`` is set to something that is not a usable domain id.

    """
    if requested is not None:
        return requested
    text = environment.get('ROS_DOMAIN_ID', '').strip()
    if text:
        try:
            return ros_domain_id(text)
        except argparse.ArgumentTypeError as error:
            raise DemoError(f'ROS_DOMAIN_ID={text!r}: {error}') from None
    return 1 + os.getpid() % 100


def child_environment(domain: int) -> dict[str, str]:
    """Return the environment of the node and the torque source: own domain, localhost only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')


def spin_until(node: Node, predicate: Any, timeout: float) -> bool:
    """Spin ``node`` until ``predicate()`` holds; return whether it did."""
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            return False
        rclpy.spin_once(node, timeout_sec=0.05)
    return True


def mount_names(node: Node, process: subprocess.Popen, log_path: Path) -> list[str]:
    """Wait for the analysis node and return its mount names."""
    client = node.create_client(GetParameters, f'{TARGET}/get_parameters')
    if not spin_until(node, lambda: client.service_is_ready() or process.poll() is not None,
                      STARTUP_TIMEOUT_S) or process.poll() is not None:
        log = log_path.read_text().strip().splitlines()
        raise DemoError('the mount_analysis node did not start: '
                        + (log[-1] if log else f'see {log_path}'))
    future = client.call_async(GetParameters.Request(names=['mount_names']))
    spin_until(node, future.done, 5.0)
    node.destroy_client(client)
    return list(parameter_value_to_python(future.result().values[0]))


def print_modes(modes: dict[str, Any]) -> None:
    """Print the undamped and damped modes as the command line's tables."""
    print('\nUndamped modes (KED = kinetic-energy distribution):')
    print(tables.undamped_modes_table(modes).text('  '))
    print(f'\nDamped (complex) modes, damping model {modes["damping_model"]}:')
    print(tables.damped_modes_table(modes).text('  '))


def print_tra(status: dict[str, Any]) -> None:
    """Print the TRA decoupling status as the command line's table."""
    print(f'\nTRA status: {tables.tra_verdict(status)} (tolerance {status["tolerance"]:g}, '
          f'damping model {status["damping_model"]})')
    print(tables.tra_table(status).text('  '))


def write_csv(path: Path, responses: list[JointState], forces: dict[int, list[float]],
              mount: str) -> None:
    """Write time, q, dq/dt, effort and the mount force per response to a CSV file."""
    dofs = list(responses[0].name) if responses else []
    header = (['t_s'] + [f'q_{d}' for d in dofs] + [f'v_{d}' for d in dofs]
              + [f'effort_{d}' for d in dofs]
              + [f'{mount}_force_{a}' for a in ('x', 'y', 'z')])
    start = header_stamp_ns(responses[0]) if responses else 0
    with path.open('w', newline='') as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for response in responses:
            ns = header_stamp_ns(response)
            writer.writerow([f'{(ns - start) * 1e-9:.9f}'] + list(response.position)
                            + list(response.velocity) + list(response.effort)
                            + forces.get(ns, [float('nan')] * 3))


def run(arguments: argparse.Namespace) -> None:
    """Run the demo (raises DemoError when a step fails)."""
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    domain = demo_domain(arguments.domain_id, os.environ)
    env = child_environment(domain)
    node_command = [sys.executable, '-m', 'mount_analysis.ros.node', '--ros-args']
    if arguments.params_file:
        node_command += ['--params-file', str(Path(arguments.params_file).resolve())]
    log_path = out / 'demo_node.log'
    print(f'Starting the mount_analysis node (ROS_DOMAIN_ID={domain}, localhost only) on '
          f'{arguments.params_file or "the built-in engine"} ...')
    with log_path.open('w') as log:
        process = subprocess.Popen(node_command, env=env, stdout=log, stderr=subprocess.STDOUT,
                                   start_new_session=True)
    rclpy.init(domain_id=domain)
    node = rclpy.create_node(f'mount_analysis_demo_{os.getpid()}')
    source = None
    try:
        names = mount_names(node, process, log_path)
        mount = names[0]
        responses: list[JointState] = []
        forces: dict[int, list[float]] = {}
        node.create_subscription(JointState, NODE_TOPICS['response'].under(TARGET),
                                 responses.append, QOS)
        node.create_subscription(
            WrenchStamped, NODE_TOPICS['mount_force'].under(TARGET, mount),
            lambda m: forces.__setitem__(
                header_stamp_ns(m), [m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]),
            QOS)
        client = MountAnalysisClient(node, TARGET, timeout_s=10.0)
        modes = client.get_modes()
        status = client.get_tra_status()
        samples = int(round(arguments.duration * arguments.rate))
        print(f'Driving it with {arguments.rpm:g} rpm engine-order torque '
              f'({arguments.amplitude:g} N m, {arguments.cylinders} cylinders) for '
              f'{arguments.duration:g} s at {arguments.rate:g} Hz ...')
        source = subprocess.Popen(
            [sys.executable, '-m', 'mount_analysis.ros.torque_source', '--ros-args',
             '-p', 'mode:=engine_order', '-p', f'rpm:={float(arguments.rpm)}',
             '-p', f'cylinders:={int(arguments.cylinders)}',
             '-p', f'amplitude:={float(arguments.amplitude)}',
             '-p', f'duration:={float(arguments.duration)}',
             '-p', f'rate_hz:={float(arguments.rate)}', '--log-level', 'warn'],
            env=env, start_new_session=True)
        spin_until(node, lambda: len(responses) >= samples and len(forces) >= samples
                   or source.poll() not in (None, 0), arguments.duration + 15.0)
        spin_until(node, lambda: source.poll() is not None, 5.0)
        if len(responses) < samples:
            raise DemoError(f'received {len(responses)} of {samples} responses')
        report(responses, forces, mount, modes, status)
        csv_path = out / 'demo_response.csv'
        write_csv(csv_path, responses, forces, mount)
        print(f'\nOutput: {csv_path} ({len(responses)} samples: t, q, dq/dt, effort, '
              f'{mount} force), node log {log_path}')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if source is not None and source.poll() is None:
            source.send_signal(signal.SIGINT)
            source.wait(timeout=10.0)
        if process.poll() is None:
            process.send_signal(signal.SIGINT)
            try:
                code = process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                process.kill()
                code = process.wait()
            print(f'Node stopped with SIGINT (exit code {code}).')


def report(responses: list[JointState], forces: dict[int, list[float]], mount: str,
           modes: dict[str, Any], status: dict[str, Any]) -> None:
    """Print the response summary, the modes table and the TRA status."""
    roll = max(abs(r.position[3]) for r in responses)
    vertical = max(abs(r.position[2]) for r in responses)
    peak = max((sum(v * v for v in f) ** 0.5 for f in forces.values()), default=0.0)
    print(f'\nResponse ({len(responses)} samples): peak roll angle theta_x {roll * 1e3:.3f} mrad '
          f'({roll * 57.29577951308232:.4f} deg), peak bounce z {vertical * 1e3:.4f} mm, '
          f'peak force of mount {mount} into the chassis {peak:.2f} N')
    print_modes(modes)
    print_tra(status)


def main(args: list[str] | None = None) -> int:
    """Parse the command line and run the demo; return the exit code."""
    parser = argparse.ArgumentParser(
        prog='demo', description='The README demo: start the mount_analysis node (built-in '
        'engine or --params-file), drive it with the engine-order torque of the idling engine, '
        'print the peak response, the modes and the TRA status, then stop the node.',
        epilog='Writes OUT/demo_response.csv and OUT/demo_node.log. Exit status: 0 ok, 1 when '
        'the node does not start or answer.')
    parser.add_argument('--params-file', help='engine parameters file (default: built-in)')
    parser.add_argument('--duration', type=float, default=3.0, help='torque duration (s)')
    parser.add_argument('--rpm', type=float, default=800.0, help='engine speed (rev/min)')
    parser.add_argument('--cylinders', type=int, default=6, help='cylinders (four-stroke)')
    parser.add_argument('--amplitude', type=float, default=100.0,
                        help='firing-torque amplitude (N m)')
    parser.add_argument('--rate', type=float, default=1000.0, help='torque sample rate (Hz)')
    parser.add_argument('--out', default='out', help='output directory')
    parser.add_argument('--domain-id', type=ros_domain_id, metavar='N',
                        help=f'ROS_DOMAIN_ID of the demo, 0 to {MAX_DOMAIN_ID} (default: '
                             '$ROS_DOMAIN_ID when set, else one from the process id)')
    arguments = parser.parse_args(args)
    try:
        run(arguments)
    except (DemoError, MountAnalysisClientError) as error:
        print(f'demo failed: {error}', file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        print('demo interrupted', file=sys.stderr)
        return 130
    return 0


if __name__ == '__main__':
    sys.exit(main())
