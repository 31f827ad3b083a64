"""
The managed (lifecycle) ``mount_analysis`` node: the plain node's interface under transitions.

Run it as ``ros2 run mount_analysis lifecycle_node [--ros-args --params-file FILE]`` or
``python -m mount_analysis.ros.lifecycle_node [--ros-args ...]``; drive it through
``~/change_state`` (``ros2 lifecycle set /mount_analysis configure``, a lifecycle manager).
It has the parameters, topics and services of :mod:`mount_analysis.ros.node` and runs the same
code (:class:`~mount_analysis.ros.node.MountAnalysisNode`), in phases:

- **configure** declares and checks the parameters (from the command line and parameters
  files) and builds the model, the publishers, the services and the latched ``~/modes`` and
  ``~/markers``; invalid parameters make it fail with the reason, logged, and the node stays
  unconfigured;
- **activate** subscribes ``torque``, starts ``/diagnostics`` and, with ``record.path`` set, a
  recording;
- **deactivate** removes the subscription (no torque is simulated until the next activate),
  stops ``/diagnostics`` and closes the recording complete (footer and summary written);
- **cleanup** and **shutdown** release what configure made: publishers, services, timers,
  parameters (but the read-only ones, fixed for the process) and the analysis worker; the
  next configure reads the parameters afresh.

``~/record`` refuses to start a recording while the node is not active.
"""

from __future__ import annotations

import sys
from typing import Any

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from mount_analysis.params import ParameterError
from mount_analysis.ros.node import MountAnalysisNode, run_node
from mount_analysis.ros.service_handlers import ServiceError
from mount_analysis.ros.usage import node_usage

LIFECYCLE_SUMMARY = (
    'A managed node: nothing runs before `configure` (which checks the parameters and builds',
    'the model) and `activate` (which subscribes torque and starts publishing and recording);',
    '`deactivate` stops the stream and closes the recording, `cleanup` releases the model.',
    'Drive it through ~/change_state: ros2 lifecycle set /mount_analysis configure',
    '',
)
# The node's entity collections (rclpy properties) and how each kind is destroyed.
ENTITY_KINDS = {
    'publishers': 'destroy_publisher',
    'subscriptions': 'destroy_subscription',
    'services': 'destroy_service',
    'timers': 'destroy_timer',
    'guards': 'destroy_guard_condition',
}


class MountAnalysisLifecycleNode(MountAnalysisNode, LifecycleNode):
    """
    The mount_analysis node as a managed node: nothing is built before ``configure``.

    Parameters
    ----------
    service_threads : list of dict, optional
        As for :class:`~mount_analysis.ros.node.MountAnalysisNode`.
    **node_options
        Passed to :class:`rclpy.lifecycle.LifecycleNode` (for example ``context``).

    """

    def __init__(self, service_threads: list[dict[str, Any]] | None = None,
                 **node_options: Any) -> None:
        super().__init__(service_threads, start=False, **node_options)
        self._unconfigured_entities = self._entities()
        self._unconfigured_parameters = set(self._parameters)
        self._configured = False
        self._active = False

    def _entities(self) -> dict[str, set[Any]]:
        """Return the node's entities of each kind of :data:`ENTITY_KINDS`."""
        return {kind: set(getattr(self, kind)) for kind in ENTITY_KINDS}

    # -- transitions ----------------------------------------------------------------------

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Check the parameters and build the model; fail with the reason when invalid."""
        try:
            self._configure_model()
        except ParameterError as error:
            reason = f'invalid parameters: {error}'
        except Exception as error:  # noqa: B902 - a transition reports, never raises
            reason = f'{type(error).__name__}: {error}'
        else:
            self._configured = True
            return TransitionCallbackReturn.SUCCESS
        self.get_logger().error(f'configure failed: {reason}')
        self._release()
        return TransitionCallbackReturn.FAILURE

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Subscribe ``torque`` and start ``/diagnostics`` and the recording."""
        self._gaps.restart()  # what was published while inactive was not lost in transport
        self._start_stream()
        self._active = True
        self.get_logger().info('active: simulating the torque stream')
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop taking torque and close the recording."""
        self._deactivate()
        self.get_logger().info('inactive: torque is no longer taken')
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Release the model, its publishers, services, timers and parameters."""
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop the stream when active and release everything, from any primary state."""
        self._deactivate()
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Release everything after a failed transition; the node goes unconfigured."""
        self._deactivate()
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _deactivate(self) -> None:
        """Stop the stream and close the recording, when active."""
        if self._active:
            self._active = False
            self._stop_stream()

    def _release(self) -> None:
        """Destroy what configure made, undeclare its parameters (also after a failure)."""
        if self._configured:
            self._configured = False
            self.remove_pre_set_parameters_callback(self._prepare_parameters)
            self.remove_on_set_parameters_callback(self._validate_parameters)
            self.remove_post_set_parameters_callback(self._apply_parameters)
            MountAnalysisNode.close_recording(self)
        for kind, destroy in ENTITY_KINDS.items():
            for entity in set(getattr(self, kind)) - self._unconfigured_entities[kind]:
                getattr(self, destroy)(entity)
        for name in set(self._parameters) - self._unconfigured_parameters:
            if not self.describe_parameter(name).read_only:  # those stay: fixed at start
                self.undeclare_parameter(name)

    # -- what differs from the plain node -------------------------------------------------

    def close_recording(self) -> None:
        """Close the recording and stop the analysis worker, when configured."""
        if self._configured:
            MountAnalysisNode.close_recording(self)

    def start_recording(self) -> str:
        """Start recording to ``record.path`` when active; return the file's path."""
        if not self._active:
            raise ServiceError('the node is not active: activate it to record')
        return super().start_recording()


def lifecycle_usage() -> str:
    """Return the ``--help`` text of the lifecycle node."""
    return node_usage('lifecycle_node', 'mount-analysis-lifecycle-node', LIFECYCLE_SUMMARY)


def main(args: list[str] | None = None) -> int:
    """
    Run the lifecycle node until SIGINT or SIGTERM; return the exit code.

    As the plain node's (:func:`mount_analysis.ros.node.run_node`), except that invalid
    parameters do not end the process: they make ``configure`` fail.
    """
    return run_node(MountAnalysisLifecycleNode, lifecycle_usage, args)


if __name__ == '__main__':
    sys.exit(main())
