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
"""

from __future__ import annotations

import json
from typing import Any, Callable

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
import rclpy.task
from std_srvs.srv import SetBool, Trigger


class MountAnalysisClientError(RuntimeError):
    """A service call that timed out or answered success=false (the text says why)."""


class MountAnalysisClient:
    """
    Typed access to ``~/get_modes``, ``~/get_tra_status``, ``~/decouple``, ``~/reset``.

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
            name: node.create_client(kind, f'{self.target}/{name}')
            for name, kind in (('get_modes', Trigger), ('get_tra_status', Trigger),
                               ('decouple', Trigger), ('reset', Trigger), ('record', SetBool))}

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

    def get_modes_async(self) -> rclpy.task.Future:
        """Request ``mount_analysis/modes/1``; the future resolves to the parsed dict."""
        return self._call_async('get_modes', Trigger.Request(), json.loads)

    def get_tra_status_async(self) -> rclpy.task.Future:
        """Request ``mount_analysis/tra/1``; the future resolves to the parsed dict."""
        return self._call_async('get_tra_status', Trigger.Request(), json.loads)

    def decouple_async(self) -> rclpy.task.Future:
        """Request a design synthesis; the future resolves to the parsed dict."""
        return self._call_async('decouple', Trigger.Request(), json.loads)

    def reset_async(self) -> rclpy.task.Future:
        """Return the simulation to rest; the future resolves to the node's message."""
        return self._call_async('reset', Trigger.Request(), str)

    def record_async(self, enable: bool) -> rclpy.task.Future:
        """Start (True) or stop (False) recording; resolves to the node's message."""
        return self._call_async('record', SetBool.Request(data=enable), str)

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

    def get_modes(self) -> dict[str, Any]:
        """Return the modes document (blocking; not from inside a callback)."""
        return self._wait(self.get_modes_async())

    def get_tra_status(self) -> dict[str, Any]:
        """Return the TRA status document (blocking; not from inside a callback)."""
        return self._wait(self.get_tra_status_async())

    def decouple(self) -> dict[str, Any]:
        """Return the decouple document (blocking; not from inside a callback)."""
        return self._wait(self.decouple_async())

    def reset(self) -> str:
        """Reset the simulation to rest and return the node's message (blocking)."""
        return self._wait(self.reset_async())

    def record(self, enable: bool) -> str:
        """Start or stop recording and return the node's message (blocking)."""
        return self._wait(self.record_async(enable))
