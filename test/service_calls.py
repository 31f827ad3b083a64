"""
A service-calling client process for the concurrency test.

Run as ``python test/service_calls.py --calls N [--node /mount_analysis]`` with ROS_DOMAIN_ID
and ROS_AUTOMATIC_DISCOVERY_RANGE set. It calls ``~/get_modes`` and ``~/get_tra_status`` of the
node in turn, ``N`` times each, one call at a time (a call not answered within ``--timeout``
seconds is sent again, up to ``--retries`` times), and prints one JSON line on stdout::

    {"answers": [[service, success, message, seconds, retries], ...], "error": ""}

``error`` tells what went wrong (a service not available, a call not answered in time).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

DISCOVERY_S = 20.0


def main(arguments: list[str] | None = None) -> int:
    """Make the calls and print the answers; return 0 when every call was answered."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--calls', type=int, default=20)
    parser.add_argument('--node', default='/mount_analysis')
    parser.add_argument('--timeout', type=float, default=15.0, help='seconds per attempt')
    parser.add_argument('--retries', type=int, default=0,
                        help='requests sent again after an attempt timed out')
    options = parser.parse_args(arguments)

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_srvs.srv import Trigger

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'service_calls_{os.getpid()}', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    answers: list[list[object]] = []
    error = ''

    def spin_until(predicate: object, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                return False
            executor.spin_once(timeout_sec=0.02)
        return True

    try:
        clients = {name: node.create_client(Trigger, f'{options.node}/{name}')
                   for name in ('get_modes', 'get_tra_status')}
        if not spin_until(lambda: all(c.service_is_ready() for c in clients.values()),
                          DISCOVERY_S):
            error = 'the services are not available'
        for _ in range(options.calls if not error else 0):
            for name, client in clients.items():
                start = time.monotonic()
                futures = []
                for _ in range(1 + options.retries):
                    futures.append(client.call_async(Trigger.Request()))
                    if spin_until(lambda: any(f.done() for f in futures), options.timeout):
                        break
                done = [f for f in futures if f.done()]
                if not done:
                    error = f'{name} did not answer within {options.timeout} s, ' \
                        f'{len(futures)} times (after {len(answers)} answers)'
                    break
                response = done[0].result()
                answers.append([name, response.success, response.message,
                                time.monotonic() - start, len(futures) - 1])
                for future in futures:
                    client.remove_pending_request(future)
            if error:
                break
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    print(json.dumps({'answers': answers, 'error': error}), flush=True)
    return 1 if error else 0


if __name__ == '__main__':
    sys.exit(main())
