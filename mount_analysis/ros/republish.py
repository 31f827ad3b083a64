"""
Republish the messages of an MCAP log on their recorded topics, with their recorded timing.

``mount-analysis replay LOG.mcap --publish`` runs :func:`publish`: the CDR bytes go out as
recorded, each topic with the QoS it was offered with (from the channel metadata), and the
recorded log times scaled by a speed factor.
"""

from __future__ import annotations

import importlib
import sys
import time
from typing import Any, Callable, Optional, Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.exceptions import InvalidTopicNameException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.validate_full_topic_name import validate_full_topic_name
import yaml

from mount_analysis.logs.reader import Log

NODE_NAME = 'mount_analysis_replay'
DEFAULT_DEPTH = 1000
#: Largest recorded history depth republished (a deeper one is refused).
MAX_DEPTH = 100_000
ACK_TIMEOUT_S = 2.0
DISCOVERY_SETTLE_S = 0.5


class RepublishError(ValueError):
    """A requested topic cannot be republished; the message names it."""


def message_class(type_name: str) -> Any:
    """
    Return the rclpy message class of ``pkg/msg/Type``.

    Parameters
    ----------
    type_name : str
        A schema name such as ``sensor_msgs/msg/JointState``.

    Returns
    -------
    type

    Raises
    ------
    LookupError
        If the package or the type is not installed.

    """
    parts = type_name.split('/')
    if len(parts) != 3 or parts[1] != 'msg':
        raise LookupError(f'{type_name!r} is not a message type name pkg/msg/Type')
    try:
        from rosidl_runtime_py.utilities import get_message
    except ImportError:  # not in the PyPI wheels: import pkg.msg directly
        get_message = None
    try:
        if get_message is not None:
            return get_message(type_name)
        return getattr(importlib.import_module(f'{parts[0]}.msg'), parts[2])
    except (ImportError, AttributeError, ValueError) as error:
        raise LookupError(f'message type {type_name} is not installed: {error}') from None


def qos_from_yaml(text: str) -> QoSProfile:
    """
    Return the rclpy QoS profile of a recorded ``offered_qos_profiles`` text.

    Parameters
    ----------
    text : str
        The channel metadata (YAML list of profiles); the first profile is used.

    Returns
    -------
    rclpy.qos.QoSProfile
        Keep-last; reliable and volatile unless the profile says otherwise.

    Raises
    ------
    ValueError
        When the recorded depth is not an integer in 1..MAX_DEPTH.

    """
    try:
        profiles = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        profiles = None
    profile = profiles[0] if isinstance(profiles, list) and profiles else {}
    profile = profile if isinstance(profile, dict) else {}
    depth = profile.get('depth') or DEFAULT_DEPTH
    if isinstance(depth, bool) or not isinstance(depth, int) or not 1 <= depth <= MAX_DEPTH:
        raise ValueError(f'recorded QoS depth {depth!r} is not an integer in 1..{MAX_DEPTH}')
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT
        if profile.get('reliability') == 'best_effort' else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if profile.get('durability') == 'transient_local' else DurabilityPolicy.VOLATILE)


def _publishers(node: Any, log: Log, wanted: Sequence[str], explicit: bool,
                warn: Callable[[str], None]) -> dict[str, Any]:
    """Create a publisher per wanted topic; skip (with a warning) types not installed."""
    publishers = {}
    for topic in wanted:
        channel = log.channels[topic]
        try:
            publishers[topic] = node.create_publisher(
                message_class(channel.type_name), topic, qos_from_yaml(channel.qos))
        except LookupError as error:
            if explicit:
                raise RepublishError(f'{topic}: {error}') from None
            warn(f'{topic} is not republished: {error}')
    return publishers


def publish(log: Log, rate: float, topics: Optional[Sequence[str]], delay: float,
            ros_args: Sequence[str], warn: Callable[[str], None]) -> int:
    """
    Republish the recorded messages with their recorded timing scaled by ``rate``.

    Parameters
    ----------
    log : Log
        A log read with the messages kept.
    rate : float
        Speed factor: a message recorded t seconds after the first goes out t / rate after.
    topics : sequence of str, optional
        The topics to republish; default all whose type is installed.
    delay : float
        Longest wait, after creating the publishers, for every topic to have a subscriber.
    ros_args : sequence of str
        ``--ros-args ...`` for rclpy.
    warn : callable
        Called with the text of each warning (a topic skipped, an interruption).

    Returns
    -------
    int
        The number of messages sent.

    Raises
    ------
    RepublishError
        When a requested topic is not in the log or its type is not installed.

    """
    wanted = list(log.channels) if topics is None else list(topics)
    missing = [topic for topic in wanted if topic not in log.channels]
    if missing:
        raise RepublishError(f'not in the log: {", ".join(missing)}')
    for topic in wanted:  # before any ROS call: names and QoS ROS would refuse
        try:
            validate_full_topic_name(topic)
        except InvalidTopicNameException as error:
            raise RepublishError(f'{topic!r} is not a valid topic name: '
                                 f'{str(error).splitlines()[0]}') from None
        try:
            qos_from_yaml(log.channels[topic].qos)
        except ValueError as error:
            raise RepublishError(f'{topic}: {error}') from None
    rclpy.init(args=['replay', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(NODE_NAME)
    sent = 0
    try:
        publishers = _publishers(node, log, wanted, topics is not None, warn)
        end = time.monotonic() + max(delay, 0.0)
        while time.monotonic() < end and not all(
                publisher.get_subscription_count() > 0 for publisher in publishers.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
        # The publisher sees a subscriber before that subscriber has matched the publisher:
        # messages sent in between arrive later in one burst, which breaks the timing.
        settle = time.monotonic() + min(DISCOVERY_SETTLE_S, max(end - time.monotonic(), 0.0))
        while time.monotonic() < settle:
            rclpy.spin_once(node, timeout_sec=0.05)
        silent = [topic for topic, publisher in publishers.items()
                  if publisher.get_subscription_count() == 0]
        if silent:
            warn(f'no subscriber after --delay {delay:g} s on {", ".join(sorted(silent))}: '
                 'their messages are published until one matches')
        per_topic, unheard = _send(log, publishers, rate)
        sent = sum(per_topic.values())
        for publisher in publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
        for topic in sorted(topic for topic, count in unheard.items() if count):
            warn(f'{unheard[topic]} of the {per_topic[topic]} messages on {topic} were '
                 'published before any subscriber existed')
        print('\n'.join(sent_report(per_topic, unheard, rate)), file=sys.stderr)
    except KeyboardInterrupt:
        warn('interrupted')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return sent


def _send(log: Log, publishers: dict[str, Any], rate: float) -> tuple[dict[str, int],
                                                                      dict[str, int]]:
    """
    Publish the kept messages of the given topics in log-time order, in real time.

    Returns the messages sent per topic, and per topic those sent while it had no subscriber
    (a topic is checked until its first subscriber has matched).
    """
    start_wall, first = time.monotonic(), None
    sent = dict.fromkeys(publishers, 0)
    unheard = dict.fromkeys(publishers, 0)
    waiting = {topic for topic, publisher in publishers.items()
               if publisher.get_subscription_count() == 0}
    for message in log.iter_messages():
        topic = message.channel.topic
        publisher = publishers.get(topic)
        if publisher is None:
            continue
        if first is None:
            first = message.log_time_ns
        due = start_wall + (message.log_time_ns - first) * 1e-9 / rate
        wait = due - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        if topic in waiting:
            if publisher.get_subscription_count() == 0:
                unheard[topic] += 1
            else:
                waiting.discard(topic)
        publisher.publish(message.data)
        sent[topic] += 1
    return sent, unheard


def sent_report(sent: dict[str, int], unheard: dict[str, int], rate: float) -> list[str]:
    """
    Return the lines that say what was republished: the total, then one line per topic.

    A topic some of whose messages went out before any subscriber existed says how many.
    """
    lines = [f'republished {sum(sent.values())} messages on {len(sent)} topics at rate '
             f'{rate:g}']
    for topic in sorted(sent):
        before = f' ({unheard[topic]} before any subscriber existed: not received)' \
            if unheard[topic] else ''
        lines.append(f'  {topic}: {sent[topic]}{before}')
    return lines
