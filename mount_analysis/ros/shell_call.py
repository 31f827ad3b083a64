"""
One service call to a running mount_analysis node from a shell command (``mount-analysis call``).

It makes its own rclpy context and a short-lived node, calls the service through
:class:`~mount_analysis.ros.client.MountAnalysisClient` and shuts everything down again, so
the command line tool needs no ROS until this module is imported.
"""

from __future__ import annotations

import os
from typing import Any

import rclpy
from rclpy.exceptions import InvalidTopicNameException
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name

from mount_analysis import service_table
from mount_analysis.ros.client import MountAnalysisClient, MountAnalysisClientError


def node_name_problem(target: str) -> str | None:
    """Return why ``target`` is not a fully qualified node name, or None when it is one."""
    if not target.startswith('/'):
        return 'not a fully qualified node name (it starts with /)'
    try:
        validate_full_topic_name(target)  # the prefix of the node's service names
    except InvalidTopicNameException as error:
        rule = str(error).splitlines()[0].removeprefix('Invalid topic name: ').rstrip(': ')
        return f'not a valid node name: {rule.replace("topic name", "the name")}'
    return None


def call_service(service: str, target: str, timeout_s: float) -> Any:
    """
    Call ``target``'s service ``service`` and return its answer.

    Parameters
    ----------
    service : str
        One of :func:`mount_analysis.service_table.shell_services`.
    target : str
        Fully qualified name of the node, e.g. ``/left/mount_analysis``.
    timeout_s : float
        Time allowed for discovery and the answer (s).

    Returns
    -------
    dict or str
        The parsed JSON document (``reset``: the node's message).

    Raises
    ------
    MountAnalysisClientError
        When no node answers within the timeout or the answer is success=false.

    """
    services = service_table.shell_services()
    if service not in services:
        raise ValueError(f'unknown service {service!r}; expected one of {", ".join(services)}')
    context = rclpy.Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node(f'mount_analysis_call_{os.getpid()}', context=context,
                                 start_parameter_services=False)
        client = MountAnalysisClient(node, target, timeout_s)
        try:
            return client.call(service)
        finally:
            client.destroy()
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


__all__ = ['call_service', 'MountAnalysisClientError', 'node_name_problem']
