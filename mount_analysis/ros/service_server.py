"""
Serve every service of :data:`mount_analysis.service_table.SERVICES` on a node.

Each ``~/NAME`` gets the handler of the same name
(:data:`mount_analysis.ros.service_handlers.HANDLERS`) and a request queue of 100. Every
answer is ``success`` and, in ``message``, strict JSON (a ``schema`` key) or a sentence; a
request that fails is answered with success false and the reason, never by the node dying.
"""

from __future__ import annotations

import inspect
from typing import Any, Callable

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node

from mount_analysis.documents import json_text
from mount_analysis.ros.qos import service_qos
from mount_analysis import service_table
from mount_analysis.ros import service_handlers
from mount_analysis.ros.interfaces import interface_class
from mount_analysis.ros.service_handlers import Handler, ServedNode
from mount_analysis.service_table import ServiceSpec


def _fill(response: Any, result: Any) -> Any:
    response.success = True
    response.message = result if isinstance(result, str) else json_text(result)
    return response


def _refuse(response: Any, error: Exception) -> Any:
    response.success = False
    response.message = str(error) or type(error).__name__
    return response


def _callback(served: ServedNode, handler: Handler) -> Callable[[Any, Any], Any]:
    """Return the rclpy callback answering with ``handler`` (a coroutine one stays async)."""
    if inspect.iscoroutinefunction(handler):
        async def answer_async(request: Any, response: Any) -> Any:
            try:
                result = await handler(served, bool(getattr(request, 'data', False)))
            except Exception as error:  # noqa: B902 - the node never dies from a request
                return _refuse(response, error)
            return _fill(response, result)

        return answer_async

    def answer(request: Any, response: Any) -> Any:
        try:
            result = handler(served, bool(getattr(request, 'data', False)))
        except Exception as error:  # noqa: B902 - the node never dies from a request
            return _refuse(response, error)
        return _fill(response, result)

    return answer


def create_services(node: Node, served: ServedNode) -> dict[str, Any]:
    """
    Create the node's services, answered by the handlers on ``served``.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the services.
    served : ServedNode
        What the handlers may ask of the node (usually the node itself).

    Returns
    -------
    dict
        The rclpy services by name.

    """
    return {spec.name: _create(node, served, spec) for spec in service_table.SERVICES}


def _create(node: Node, served: ServedNode, spec: ServiceSpec) -> Any:
    group = MutuallyExclusiveCallbackGroup() if spec.own_callback_group else None
    return node.create_service(interface_class(spec.srv_type), spec.relative_name,
                               _callback(served, service_handlers.HANDLERS[spec.name]),
                               qos_profile=service_qos(), callback_group=group)
