"""
The services of the ``mount_analysis`` node (a mixin of its node class).

``~/get_modes``, ``~/get_tra_status``, ``~/get_static``, ``~/decouple``, ``~/reset``
(std_srvs/Trigger) and
``~/record`` (std_srvs/SetBool), each with a request queue of 100. Every answer is
``success`` and, in ``message``, strict JSON (a ``schema`` key) or a sentence; a request that
fails is answered with success false and the reason, never by the node dying.
"""

from __future__ import annotations

from typing import Any, Callable

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool, Trigger

from mount_analysis.design.decouple import apply_result, decouple_document
from mount_analysis.documents import json_text, modes_document, tra_document
from mount_analysis.load_documents import static_document
from mount_analysis.ros.qos import service_qos


class ServiceError(RuntimeError):
    """A service request that cannot be met; its message is the answer."""


class NodeServices:
    """The node's services; the node provides the model, the simulation and the recording."""

    def _create_services(self) -> None:
        """Create the six services."""
        self.create_service(Trigger, '~/get_modes', self._on_get_modes, qos_profile=service_qos())
        self.create_service(Trigger, '~/get_tra_status', self._on_get_tra_status,
                            qos_profile=service_qos())
        self.create_service(Trigger, '~/get_static', self._on_get_static,
                            qos_profile=service_qos())
        # Its own callback group: while a decouple is awaited, the default (mutually
        # exclusive) group stays free for the torque subscription.
        self.create_service(Trigger, '~/decouple', self._on_decouple, qos_profile=service_qos(),
                            callback_group=MutuallyExclusiveCallbackGroup())
        self.create_service(Trigger, '~/reset', self._on_reset, qos_profile=service_qos())
        self.create_service(SetBool, '~/record', self._on_record, qos_profile=service_qos())

    def _answer(self, response: Any, produce: Callable[[], Any]) -> Any:
        """Fill a Trigger/SetBool response from ``produce``; any failure becomes success=false."""
        try:
            result = produce()
        except Exception as error:  # noqa: B902 - the node never dies from a request
            response.success = False
            response.message = str(error) or type(error).__name__
            return response
        response.success = True
        response.message = result if isinstance(result, str) else json_text(result)
        return response

    def _on_get_modes(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """Answer ``~/get_modes`` with ``mount_analysis/modes/1``."""
        return self._answer(response, lambda: modes_document(self.analysis()))

    def _on_get_tra_status(self, request: Trigger.Request,
                           response: Trigger.Response) -> Any:
        """Answer ``~/get_tra_status`` with ``mount_analysis/tra/1``."""
        return self._answer(response, lambda: tra_document(self.analysis()))

    def _on_get_static(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """Answer ``~/get_static`` with ``mount_analysis/static/1`` (static.* of the node)."""
        return self._answer(response, lambda: static_document(self._config))

    async def _on_decouple(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """
        Answer ``~/decouple`` with ``mount_analysis/decouple/1`` for ``decouple.variables``.

        The design synthesis runs in the analysis worker thread on the model of the moment of
        the request, and the request is answered when it is done; the stream is simulated
        meanwhile. With ``decouple.apply`` true, a successful result is applied through the
        node's own parameters (atomically), so get_parameters, the services, the simulation
        and the recording all see it; the document's ``applied`` says whether it was.
        success is false when no design meets the tolerance, with the best residual found.
        """
        config = self._config
        try:
            document = await self._worker.run(
                decouple_document, config, list(config.decouple_variables),
                source=f'node {self.get_fully_qualified_name()}')
        except Exception as error:  # noqa: B902 - the node never dies from a request
            response.success = False
            response.message = str(error) or type(error).__name__
            return response

        def finish() -> str:
            document['applied'] = False
            if config.decouple_apply and document['success']:
                changes = [Parameter(name, value=value)
                           for name, value in apply_result(document).items()]
                result = self.set_parameters_atomically(changes)
                if not result.successful:
                    raise ServiceError(f'decouple found a design but applying it was '
                                       f'rejected: {result.reason}')
                document['applied'] = True
            if not document['success']:
                raise ServiceError(json_text(document))
            return json_text(document)

        return self._answer(response, finish)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Any:
        """Return the simulation to rest; the next message starts from rest at its stamp."""
        def reset() -> str:
            self._simulation.reset()
            self._steps_to_publication = 0
            self._recording.reset()
            self._markers.reset()
            return 'simulation reset to rest'

        return self._answer(response, reset)

    def _on_record(self, request: SetBool.Request, response: SetBool.Response) -> Any:
        """Start (true: to ``record.path``) or stop (false) recording; say which file."""
        def toggle() -> str:
            if request.data:
                return f'recording to {self._recording.start()}'
            return self._recording.stop()

        return self._answer(response, toggle)
