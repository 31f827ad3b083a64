"""
The ROS tests' domains: held under a machine-wide lock, never shared with a foreign node.

A ``mount_analysis`` node started outside the suite (by hand, by another clone) sits on some
domain; the suite must neither hand that domain out nor see that node.
"""

import subprocess
import sys
import time

import domain_coordinator
from domain_lock import domain_in_use, next_domain, release_all
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rostest_utils import CONFIG_DIR, domain_id, node_and_client, REPO_ROOT, start_node

PARAMS_FILE = CONFIG_DIR / 'focalized_hydraulic.yaml'
CONFIG_MASS_KG = 50.5  # body.mass in PARAMS_FILE; the built-in engine is heavier


def test_a_held_domain_is_refused_to_every_other_process():
    """While this process holds a domain id, another process cannot lock the same id."""
    held = domain_id(offset=900)
    script = (
        'import domain_coordinator, sys\n'
        'try:\n'
        f'    with domain_coordinator.domain_id(selector=lambda: {held}):\n'
        '        sys.exit(0)\n'
        'except RuntimeError:\n'
        '    sys.exit(3)\n')
    other = subprocess.run([sys.executable, '-c', script], cwd=REPO_ROOT / 'test',
                           timeout=30)
    assert other.returncode == 3
    assert domain_id(offset=900) == held and domain_id(offset=901) != held
    release_all()
    with domain_coordinator.domain_id(selector=lambda: held) as again:
        assert again == held


def wait_until_in_use(domain, process, timeout=20.0):
    """Wait until a DDS participant listens on ``domain``; fail if ``process`` ends first."""
    end = time.monotonic() + timeout
    while not domain_in_use(domain):
        assert process.returncode is None, process.stderr()
        assert time.monotonic() < end, f'nothing listens on domain {domain}'
        time.sleep(0.05)


def test_a_foreign_node_on_the_next_domain_is_not_seen():
    """
    A foreign node on the domain the suite would take next is avoided, not talked to.

    The foreign node runs the built-in engine; the suite's node runs PARAMS_FILE, whose body
    mass tells the two apart.
    """
    offset = 902
    foreign_domain = next_domain(offset)
    foreign = start_node(foreign_domain)
    try:
        wait_until_in_use(foreign_domain, foreign)
        domain = domain_id(offset)
        assert domain != foreign_domain
        with node_and_client(domain, PARAMS_FILE, name='isolation_tester') as (_, client):
            response = client.call(GetParameters, '/mount_analysis/get_parameters',
                                   GetParameters.Request(names=['body.mass']))
            assert parameter_value_to_python(response.values[0]) == CONFIG_MASS_KG
            names = client.node.get_node_names_and_namespaces()
            assert names.count(('mount_analysis', '/')) == 1
        assert foreign.returncode is None, foreign.stderr()
    finally:
        foreign.stop()
        foreign.close()
