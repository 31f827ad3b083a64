"""
The topics of the ``mount_analysis`` node: one entry each (ROS-free).

An entry gives the topic's name (public interface: keep it), its message type, its QoS role
(:mod:`mount_analysis.ros.qos` makes the profile of each role), the text of ``--help`` and the
key under which a recording's ``mount_analysis/info`` record names it. The node creates its
subscription and publishers from here; the usage text, the recording's metadata and the demo
read the names from here.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TopicSpec:
    """
    One topic of the node: the torque it takes in, or one of its outputs.

    The per-mount force topic is one entry for all the mounts.

    Attributes
    ----------
    role : str
        What the node does with it (the key of :data:`NODE_TOPICS`).
    name : str
        Node-relative name; ``{}`` stands for a mount's name in a per-mount topic.
    msg_type : str
        Message type, e.g. ``sensor_msgs/msg/JointState``.
    qos : str
        QoS role: ``torque`` (``torque_qos``, ``stream.depth``), ``stream``
        (``publish.reliability``), ``latched`` (transient-local, depth 1) or ``diagnostics``.
    help : str
        What it carries, for ``--help`` (``in:`` or ``out:`` first).
    info_key : str or None
        Key of its resolved name in the recording's info record (None: not named there).

    """

    role: str
    name: str
    msg_type: str
    qos: str
    help: str
    info_key: str | None = None

    @property
    def usage_name(self) -> str:
        """Return the name as ``--help`` shows it (``<name>`` for a mount's name)."""
        return self.name.format('<name>')

    def under(self, node: str, mount: str = '') -> str:
        """Return the topic's full name for the node called ``node`` (e.g. ``/left/node``)."""
        name = self.name.format(mount)
        return f'{node.rstrip("/")}/{name[2:]}' if name.startswith('~/') else name


NODE_TOPICS: dict[str, TopicSpec] = {topic.role: topic for topic in (
    TopicSpec('torque', 'torque', 'geometry_msgs/msg/WrenchStamped', 'torque',
              'in: [force; torque] about the CG, body frame, stamped', 'torque_topic'),
    TopicSpec('response', '~/response', 'sensor_msgs/msg/JointState', 'stream',
              'out: q, dq/dt, applied force per step', 'response_topic'),
    TopicSpec('mount_force', '~/mounts/{}/force', 'geometry_msgs/msg/WrenchStamped', 'stream',
              'out: force of each mount into the chassis'),
    TopicSpec('mount_local_force', '~/mounts/{}/local_force', 'geometry_msgs/msg/WrenchStamped',
              'stream', 'out: the same along the mount\'s p, q, r axes (frame <frame_id>/<name>)'),
    TopicSpec('modes', '~/modes', 'std_msgs/msg/String', 'latched',
              'out: modes JSON (transient-local)', 'modes_topic'),
    TopicSpec('diagnostics', '/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
              'diagnostics', 'out: 1 Hz, a status "<node>: <concern>" per concern: TRA '
              'decoupling, torque stream, recording, decouple worker', 'diagnostics_topic'),
    TopicSpec('markers', '~/markers', 'visualization_msgs/msg/MarkerArray', 'latched',
              'out: 3-D scene of the body, mounts and axes (transient-local)'),
)}
"""The node's topics by role: the torque it subscribes, then what it publishes."""
MOUNT_FORCE_PREFIX_KEY = 'mount_force_prefix'
"""Info-record key of the mount forces' prefix: mount ``<name>`` is ``<prefix><name>/force``."""
