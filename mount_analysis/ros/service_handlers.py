"""
What the node's services answer: one handler per service, given the node's declared interface.

A handler gets a :class:`ServedNode` (what a service may ask of the node: its model and
analysis, the worker, its parameters, the simulation and the recording) and the request's
data (SetBool's ``data``; False for Trigger) and returns the answer: a document (sent as
strict JSON with a ``schema`` key) or a sentence. It raises to refuse;
:mod:`mount_analysis.ros.service_server` turns that into success false with the reason. A
handler may be a coroutine (awaited, the stream simulated meanwhile). Nothing here imports
rclpy.
"""

from __future__ import annotations

from typing import Any, Awaitable, Callable, Protocol, runtime_checkable

from mount_analysis.analysis import Analysis
from mount_analysis.design.decouple import apply_result, decouple_document
from mount_analysis.documents import json_text, modes_document, tra_document
from mount_analysis.load_documents import static_document
from mount_analysis.params import Configuration, parameters_from_configuration


class ServiceError(RuntimeError):
    """A service request that cannot be met; its message is the answer."""


@runtime_checkable
class ServedNode(Protocol):
    """What the node offers its service handlers (the node implements it)."""

    @property
    def configuration(self) -> Configuration:
        """Return the model and settings the node runs."""

    def analysis(self) -> Analysis:
        """Return the modal and TRA analysis of the running model."""

    def analysis_when_ready(self) -> Awaitable[Analysis]:
        """Return the running model's analysis once done (the stream is simulated meanwhile)."""

    def get_fully_qualified_name(self) -> str:
        """Return the node's fully qualified name."""

    def run_in_worker(self, function: Callable[..., Any], *args: Any,
                      **kwargs: Any) -> Awaitable[Any]:
        """Run ``function(*args, **kwargs)`` in the analysis worker; await the result."""

    def apply_parameters(self, values: dict[str, Any]) -> str | None:
        """Set parameters atomically; return None, or the reason they were rejected."""

    def reset_simulation(self) -> None:
        """Return the simulation, its publication count, recording and markers to rest."""

    def start_recording(self) -> str:
        """Start recording to ``record.path``; return the file's path."""

    def stop_recording(self) -> str:
        """Stop recording; return what was written."""


async def get_modes(node: ServedNode, data: bool) -> dict[str, Any]:
    """Answer ``~/get_modes`` with ``mount_analysis/modes/1`` (awaiting a new model's)."""
    return modes_document(await node.analysis_when_ready())


async def get_tra_status(node: ServedNode, data: bool) -> dict[str, Any]:
    """Answer ``~/get_tra_status`` with ``mount_analysis/tra/1`` (awaiting a new model's)."""
    return tra_document(await node.analysis_when_ready())


def get_static(node: ServedNode, data: bool) -> dict[str, Any]:
    """Answer ``~/get_static`` with ``mount_analysis/static/1`` of the running model."""
    return static_document(node.configuration)


def model_changes(started: Configuration, running: Configuration) -> list[str]:
    """Return the model parameters that differ between two configurations, sorted."""
    before = parameters_from_configuration(started)
    after = parameters_from_configuration(running)
    settings = set(started.node.values) | set(running.node.values)
    return sorted(name for name in set(before) | set(after)
                  if name not in settings and before.get(name) != after.get(name))


async def decouple(node: ServedNode, data: bool) -> str:
    """
    Answer ``~/decouple`` with ``mount_analysis/decouple/1`` for ``decouple.variables``.

    The design synthesis runs in the analysis worker on the model of the moment of the
    request, and the request is answered when it is done; the stream is simulated meanwhile.
    With ``decouple.apply`` true, a successful result is applied through the node's own
    parameters (atomically), so get_parameters, the services, the simulation and the
    recording all see it; the document's ``applied`` says whether it was. The request fails
    when no design meets the tolerance, with the best residual found, and, with
    ``decouple.apply`` true, when the model changed while the worker ran (``stale``, naming
    the parameters that changed; nothing is applied).
    """
    config = node.configuration
    document = await node.run_in_worker(
        decouple_document, config, list(config.node.decouple.variables),
        source=f'node {node.get_fully_qualified_name()}')
    document['applied'] = False
    if config.node.decouple.apply and document['success']:
        changed = model_changes(config, node.configuration)
        if changed:
            raise ServiceError(f'stale: the model changed while decouple ran '
                               f'({", ".join(changed)}); nothing applied')
        reason = node.apply_parameters(apply_result(document))
        if reason is not None:
            raise ServiceError(f'decouple found a design but applying it was rejected: '
                               f'{reason}')
        document['applied'] = True
    if not document['success']:
        raise ServiceError(json_text(document))
    return json_text(document)


def reset(node: ServedNode, data: bool) -> str:
    """Return the simulation to rest; the next message starts from rest at its stamp."""
    node.reset_simulation()
    return 'simulation reset to rest'


def record(node: ServedNode, data: bool) -> str:
    """Start (true: to ``record.path``) or stop (false) recording; say which file."""
    if data:
        return f'recording to {node.start_recording()}'
    return node.stop_recording()


Handler = Callable[[ServedNode, bool], Any]
HANDLERS: dict[str, Handler] = {handler.__name__: handler for handler in (
    get_modes, get_tra_status, get_static, decouple, reset, record)}
