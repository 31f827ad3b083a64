"""
ROS domain ids for tests, each held under a lock shared by every process on the machine.

A test asks :func:`locked_domain` for a domain id; the id is reserved with
ros-jazzy-domain-coordinator (a TCP port bound for as long as the id is held, so two test
processes never hold the same id) and is skipped when a DDS participant that does not take
part in the coordination, such as a ``mount_analysis`` node someone started by hand, already
uses it: Fast DDS binds the unicast discovery port ``7400 + 250 d + 10 + 2 i`` of participant
``i`` on domain ``d`` exclusively, so a port that cannot be bound means someone is there.

The ids stay held until :func:`release_all` (the test modules' autouse fixture in
conftest.py calls it when a module ends), and the same ``offset`` gives the same id until
then, so that a module-scoped node and the tests that talk to it agree.  This module does not
import rclpy: conftest.py imports it for every test.
"""

from __future__ import annotations

from contextlib import ExitStack
import os
import socket
from typing import Callable, Iterator

import domain_coordinator

#: Domain ids the coordinator hands out (domain_coordinator's range).
DOMAINS = range(1, 101)
#: RTPS well-known port parameters (DDS-RTPS 2.x, 9.6.1.1): PB + DG * domain + d1 + PG * i.
PORT_BASE, DOMAIN_GAIN, DISCOVERY_UNICAST_OFFSET, PARTICIPANT_GAIN = 7400, 250, 10, 2
#: Participant indices probed: Fast DDS gives each new participant the lowest free one.
PROBED_PARTICIPANTS = 8

_held: dict[int, int] = {}
_locks = ExitStack()


def participant_ports(domain: int) -> list[int]:
    """Return the unicast discovery ports of the first participants on ``domain``."""
    base = PORT_BASE + DOMAIN_GAIN * domain + DISCOVERY_UNICAST_OFFSET
    return [base + PARTICIPANT_GAIN * index for index in range(PROBED_PARTICIPANTS)]


def domain_in_use(domain: int) -> bool:
    """Return whether a DDS participant already listens on ``domain`` (on this machine)."""
    for port in participant_ports(domain):
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            probe.bind(('', port))
        except OSError:
            return True
        finally:
            probe.close()
    return False


def candidates(offset: int) -> Iterator[int]:
    """
    Yield the free-looking domain ids in the order this process tries them.

    The order starts at a point that depends on the pid and ``offset`` (as the ids did before
    the lock), so that parallel test processes rarely try the same id first.
    """
    start = (os.getpid() + offset) % len(DOMAINS)
    for step in range(len(DOMAINS)):
        domain = DOMAINS[(start + step) % len(DOMAINS)]
        if domain not in _held.values() and not domain_in_use(domain):
            yield domain


def selector(offset: int) -> Callable[[], int]:
    """Return a domain_coordinator selector over :func:`candidates` (RuntimeError at the end)."""
    remaining = candidates(offset)

    def select() -> int:
        try:
            return next(remaining)
        except StopIteration:
            raise RuntimeError(f'no free ROS domain id in {DOMAINS}') from None

    return select


def next_domain(offset: int = 0) -> int:
    """Return the id :func:`locked_domain` would hand out for ``offset`` now (not held)."""
    with domain_coordinator.domain_id(selector=selector(offset)) as domain:
        return domain


def locked_domain(offset: int = 0) -> int:
    """
    Return a domain id held by this process under the machine-wide lock.

    Parameters
    ----------
    offset : int
        Key of the id within the current module: the same offset gives the same id until
        :func:`release_all`, different offsets give different ids.

    Raises
    ------
    RuntimeError
        When no id of :data:`DOMAINS` is free.

    """
    if offset not in _held:
        _held[offset] = _locks.enter_context(domain_coordinator.domain_id(selector(offset)))
    return _held[offset]


def release_all() -> None:
    """Release every id this process holds."""
    _held.clear()
    _locks.close()
