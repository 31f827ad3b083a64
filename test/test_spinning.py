"""
Stopping a spinning node (mount_analysis.ros.spinning): a clean stop exits 0, a stuck one not.

Each case runs in a child process, since a stuck callback ends its process with ``os._exit``.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

from mount_analysis.ros.spinning import EXIT_STUCK
import pytest
from rostest_utils import domain_id, ros_environment

PROBE = textwrap.dedent('''
    import sys
    import threading
    import time

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from mount_analysis.ros.spinning import spin_until_stopped

    rclpy.init()
    node = rclpy.create_node('spinning_probe')
    stop = threading.Event()
    callback_s = float(sys.argv[1])


    def work():
        stop.set()
        time.sleep(callback_s)


    timer = node.create_timer(0.01, work)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin_until_stopped(executor, stop, 0.05, lambda: print('on_stuck', flush=True),
                       grace_s=0.5)
    print('returned', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
''')


@pytest.mark.parametrize('callback_s, code, said', [(0.0, 0, 'returned'),
                                                    (60.0, EXIT_STUCK, 'on_stuck')])
def test_a_callback_stuck_past_the_grace_exits_non_zero(callback_s, code, said):
    """A callback that finishes lets spinning return; one still running exits EXIT_STUCK."""
    result = subprocess.run([sys.executable, '-c', PROBE, str(callback_s)],
                            capture_output=True, text=True, timeout=120,
                            env=ros_environment(domain_id(7)), start_new_session=True)
    assert EXIT_STUCK != 0
    assert result.returncode == code, result.stdout + result.stderr
    assert result.stdout.split() == [said], result.stdout + result.stderr
