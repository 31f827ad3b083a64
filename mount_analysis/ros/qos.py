"""
The QoS profiles of the node's topics and services.

Every stream (torque in, ``~/response`` and the mount forces out) is keep-last with a depth
(``stream.depth`` for the torque, 1000 for the outputs) and a reliability: ``torque_qos`` for
the torque, ``publish.reliability`` for the outputs (both reliable by default); the services
hold a burst of 100 requests (rclpy's default of 10 loses the rest).
"""

from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STREAM_DEPTH = 1000
SERVICE_DEPTH = 100
# Publishers without QoS-event handlers: each handler is one more entity in every executor
# wait, which is what limits the message rate. The torque subscription and ~/response keep
# rclpy's default handlers (incompatible-QoS warnings).
QUIET = PublisherEventCallbacks(use_default_callbacks=False)
RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
               'best_effort': ReliabilityPolicy.BEST_EFFORT}


def stream_qos(reliability: str = 'reliable', depth: int = STREAM_DEPTH) -> QoSProfile:
    """Return the QoS of the torque, response and mount-force streams (keep-last depth)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=RELIABILITY[reliability])


def service_qos() -> QoSProfile:
    """Return the QoS of the services: reliable, keep-last 100 requests."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SERVICE_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def latched_qos() -> QoSProfile:
    """Return the QoS of ``~/modes``: reliable, transient-local, depth 1."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
