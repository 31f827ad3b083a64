"""
The services of the ``mount_analysis`` node: one entry each (ROS-free).

An entry names the service (``~/NAME``, public interface: keep it), its ``std_srvs`` type,
the text of ``--help``, whether the answer is a JSON document or a sentence, and whether
``mount-analysis call`` offers it. The node's server (:mod:`mount_analysis.ros.service_server`)
serves every entry with the handler of the same name
(:data:`mount_analysis.ros.service_handlers.HANDLERS`), the client
(:class:`mount_analysis.ros.client.MountAnalysisClient`) has ``NAME()`` and ``NAME_async()``
for every entry, and the usage texts and ``mount-analysis call`` list them from here.
Nothing here imports rclpy, so the command line reads it without ROS.
"""

from __future__ import annotations

from dataclasses import dataclass

TRIGGER = 'std_srvs/srv/Trigger'
SET_BOOL = 'std_srvs/srv/SetBool'


@dataclass(frozen=True)
class ServiceSpec:
    """
    One service of the node.

    Attributes
    ----------
    name : str
        The service is ``~/NAME``; the client method and the ``mount-analysis call`` word are
        NAME too.
    srv_type : str
        ``std_srvs/srv/Trigger`` (no request data) or ``std_srvs/srv/SetBool`` (a bool).
    help : str
        What it answers, for ``--help`` and the command line.
    json_answer : bool
        Whether a successful answer's ``message`` is a JSON document (else a sentence).
    in_shell : bool
        Whether ``mount-analysis call`` offers it (a request without data).
    own_callback_group : bool
        Whether its requests run in a callback group of their own (a long request that is
        awaited, so that the torque stream is served meanwhile).

    """

    name: str
    srv_type: str
    help: str
    json_answer: bool = True
    in_shell: bool = True
    own_callback_group: bool = False

    @property
    def relative_name(self) -> str:
        """Return the node-relative service name, ``~/NAME``."""
        return f'~/{self.name}'


SERVICES: tuple[ServiceSpec, ...] = (
    ServiceSpec('get_modes', TRIGGER, 'modes JSON (mount_analysis/modes/1)',
                own_callback_group=True),
    ServiceSpec('get_tra_status', TRIGGER, 'TRA status JSON (mount_analysis/tra/1)',
                own_callback_group=True),
    ServiceSpec('get_static', TRIGGER, 'static load cases JSON (mount_analysis/static/1)'),
    ServiceSpec('decouple', TRIGGER, 'design synthesis for decouple.variables',
                own_callback_group=True),
    ServiceSpec('reset', TRIGGER, 'simulation back to rest', json_answer=False),
    ServiceSpec('record', SET_BOOL, 'start (true) or stop (false) recording',
                json_answer=False, in_shell=False),
)


def service_spec(name: str) -> ServiceSpec:
    """
    Return the entry of the service ``name``.

    Raises
    ------
    ValueError
        For a name that is not a service of the node.

    """
    for spec in SERVICES:
        if spec.name == name:
            return spec
    raise ValueError(f'unknown service {name!r}; expected one of '
                     f'{", ".join(spec.name for spec in SERVICES)}')


def shell_services() -> tuple[str, ...]:
    """Return the names ``mount-analysis call`` offers (the requests without data)."""
    return tuple(spec.name for spec in SERVICES if spec.in_shell)
