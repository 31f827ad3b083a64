"""
A small client for the ``mount_analysis`` node's services, for other rclpy nodes.

From a plain script (the node is not spinning elsewhere) use the blocking methods::

    client = MountAnalysisClient(node)           # target '/mount_analysis', 5 s timeout
    modes = client.get_modes()                    # dict, schema mount_analysis/modes/1
    status = client.get_tra_status()              # dict, schema mount_analysis/tra/1

They spin ``node`` until the answer arrives. Inside a callback of a spinning node never block:
use the ``*_async`` methods, which return an :class:`rclpy.task.Future` resolving to the same
result (or holding a :class:`MountAnalysisClientError`), e.g. ``status = await
client.get_tra_status_async()`` in a coroutine callback.

There is a ``NAME()`` and a ``NAME_async()`` for every service of
:data:`mount_analysis.service_table.SERVICES` (``record`` takes the bool of its request).
"""

from __future__ import annotations

import json
from typing import Any, Callable

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
import rclpy.task

from mount_analysis import service_table
from mount_analysis.ros.interfaces import interface_class


class MountAnalysisClientError(RuntimeError):
    """A service call that timed out or answered success=false (the text says why)."""


class MountAnalysisClient:
    """
    Access to the node's services: ``NAME()`` (blocking) and ``NAME_async()`` for each.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the service clients.
    target : str
        Fully qualified name of the mount_analysis node.
    timeout_s : float
        Time allowed for each call, including waiting for the service (s).

    """

    def __init__(self, node: Node, target: str = '/mount_analysis',
                 timeout_s: float = 5.0) -> None:
        self._node = node
        self.target = target.rstrip('/')
        self.timeout_s = timeout_s
        self._clients = {
            spec.name: node.create_client(interface_class(spec.srv_type),
                                          f'{self.target}/{spec.name}')
            for spec in service_table.SERVICES}

    def destroy(self) -> None:
        """Destroy the service clients."""
        for client in self._clients.values():
            self._node.destroy_client(client)
        self._clients.clear()

    # -- asynchronous ---------------------------------------------------------------------

    def _call_async(self, name: str, request: Any,
                    parse: Callable[[str], Any]) -> rclpy.task.Future:
        """Call service ``name``; the future resolves to ``parse(message)`` or an error."""
        client = self._clients[name]
        result = rclpy.task.Future()
        service = f'{self.target}/{name}'
        if not client.service_is_ready():
            # Without discovery yet give it the timeout, checked by the timer below.
            pending = None
        else:
            pending = client.call_async(request)
        state = {'pending': pending}

        def finish(done: rclpy.task.Future) -> None:
            if result.done():
                return
            timer.cancel()
            self._node.destroy_timer(timer)
            response = done.result()
            if response is None:
                result.set_exception(MountAnalysisClientError(f'{service}: call failed'))
            elif not response.success:
                result.set_exception(MountAnalysisClientError(f'{service}: {response.message}'))
            else:
                try:
                    result.set_result(parse(response.message))
                except ValueError as error:
                    result.set_exception(MountAnalysisClientError(
                        f'{service}: unreadable answer: {error}'))

        ticks = {'left': max(1, int(round(self.timeout_s / 0.05)))}

        def tick() -> None:
            if result.done():
                return
            if state['pending'] is None and client.service_is_ready():
                state['pending'] = client.call_async(request)
                state['pending'].add_done_callback(finish)
            ticks['left'] -= 1
            if ticks['left'] <= 0:
                timer.cancel()
                self._node.destroy_timer(timer)
                if state['pending'] is not None:
                    client.remove_pending_request(state['pending'])
                result.set_exception(MountAnalysisClientError(
                    f'{service}: no answer within {self.timeout_s:g} s'))

        timer = self._node.create_timer(0.05, tick)
        if pending is not None:
            pending.add_done_callback(finish)
        return result

    def call_async(self, name: str, *data: bool) -> rclpy.task.Future:
        """
        Call service ``name`` (with SetBool's ``data``); the future resolves to its answer.

        The answer is the parsed JSON document, or the node's sentence (see
        :class:`~mount_analysis.service_table.ServiceSpec`).
        """
        spec = service_table.service_spec(name)
        request = interface_class(spec.srv_type).Request(**({'data': data[0]} if data else {}))
        return self._call_async(name, request, json.loads if spec.json_answer else str)

    def call(self, name: str, *data: bool) -> Any:
        """Call service ``name`` and return its answer (blocking; not from a callback)."""
        return self._wait(self.call_async(name, *data))

    def __getattr__(self, attribute: str) -> Callable[..., Any]:
        """Return ``NAME_async`` and ``NAME`` of every service as bound calls."""
        name = attribute.removesuffix('_async')
        if name.startswith('_') or name not in {s.name for s in service_table.SERVICES}:
            raise AttributeError(attribute)
        call = self.call_async if attribute.endswith('_async') else self.call
        return lambda *data: call(name, *data)

    # -- blocking (plain scripts only) ----------------------------------------------------

    def _wait(self, future: rclpy.task.Future) -> Any:
        """
        Spin the node until ``future`` is done and return its result (raises its error).

        Uses the node's executor when the node is in it, else a temporary executor on the
        node's context. (``rclpy.spin_once(node)`` leaves ``node.executor`` pointing at the
        global executor after it has removed the node from it.)
        """
        timeout = self.timeout_s + 1.0
        executor = self._node.executor
        if executor is not None and self._node in executor.get_nodes():
            executor.spin_until_future_complete(future, timeout_sec=timeout)
        else:
            executor = SingleThreadedExecutor(context=self._node.context)
            executor.add_node(self._node)
            try:
                executor.spin_until_future_complete(future, timeout_sec=timeout)
            finally:
                executor.remove_node(self._node)
                executor.shutdown()
        if not future.done():
            future.cancel()
            raise MountAnalysisClientError(f'{self.target}: no answer within '
                                           f'{self.timeout_s:g} s')
        return future.result()
