"""
Logs of the node's layout written without a node, of any length (tests and bench/).

:func:`write_decompression_bomb` writes a tiny file of one huge chunk.
:func:`write_node_log` writes what a recording node writes for ``count`` torque messages: the
``mount_analysis/info`` and ``mount_analysis/model`` records, the torque, the simulated
``~/response`` and every ``~/mounts/<name>/force`` (the simulation is the node's own
:class:`~mount_analysis.simulation.Simulation`, so ``replay --check`` must agree exactly).
"""

from __future__ import annotations

from pathlib import Path
import struct

from geometry_msgs.msg import WrenchStamped
from mount_analysis import __version__
from mount_analysis.analysis import analyse
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.logs.format import INFO_RECORD, info_metadata, MODEL_RECORD
from mount_analysis.logs.format import model_metadata
from mount_analysis.logs.reader import MCAP_MAGIC
from mount_analysis.logs.writer import McapRecorder
from mount_analysis.params import load_configuration
from mount_analysis.simulation import Simulation
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'focalized_hydraulic.yaml'
NODE = '/mount_analysis'
TORQUE = '/torque'
START_NS = 10 ** 9
STEP_NS = 1_000_000


def write_node_log(path: str | Path, count: int, with_torque: bool = True) -> None:
    """
    Write a node-like log of ``count`` torque messages (1 kHz) and their outputs.

    Parameters
    ----------
    path : path
        The MCAP file to write.
    count : int
        Torque messages (each with its response and mount forces).
    with_torque : bool
        False: the metadata only, no message at all.

    """
    config = load_configuration(CONFIG)
    analysis = analyse(config)
    simulation = Simulation(config.system.design(), config.node.frame_id)
    topics = {'torque_topic': TORQUE, 'response_topic': f'{NODE}/response',
              'mount_force_prefix': f'{NODE}/mounts/', 'modes_topic': f'{NODE}/modes',
              'diagnostics_topic': '/diagnostics'}
    with McapRecorder(path) as recorder:
        recorder.add_metadata(INFO_RECORD, info_metadata(__version__, NODE, 0, topics))
        recorder.add_metadata(MODEL_RECORD, model_metadata(
            config, {'modes': modes_document(analysis), 'tra': tra_document(analysis)}, 0,
            'start', __version__, simulation))
        if not with_torque:
            return
        torque_channel = recorder.add_channel(TORQUE, 'geometry_msgs/msg/WrenchStamped')
        response_channel = recorder.add_channel(f'{NODE}/response', 'sensor_msgs/msg/JointState')
        mount_channels = [recorder.add_channel(f'{NODE}/mounts/{name}/force',
                                               'geometry_msgs/msg/WrenchStamped')
                          for name in config.system.mount_names]
        torque, response, force = WrenchStamped(), JointState(), WrenchStamped()
        torque.header.frame_id = config.node.frame_id
        for k in range(count):
            stamp = START_NS + k * STEP_NS
            torque.header.stamp.sec, torque.header.stamp.nanosec = divmod(stamp, 10 ** 9)
            torque.wrench.torque.x = float((k * 7919) % 200 - 100)
            wrench = (0.0, 0.0, 0.0, torque.wrench.torque.x, 0.0, 0.0)
            recorder.write(torque_channel, serialize_message(torque), stamp + 1, stamp)
            result = simulation.accept(stamp, config.node.frame_id, wrench)
            response.header.stamp = torque.header.stamp
            response.position = result.position.tolist()
            response.velocity = result.velocity.tolist()
            response.effort = result.effort.tolist()
            recorder.write(response_channel, serialize_message(response), stamp + 2, stamp)
            force.header.stamp = torque.header.stamp
            for channel, row in zip(mount_channels, result.mount_wrenches.tolist()):
                force.wrench.force.x, force.wrench.force.y, force.wrench.force.z = row[:3]
                force.wrench.torque.x, force.wrench.torque.y, force.wrench.torque.z = row[3:]
                recorder.write(channel, serialize_message(force), stamp + 3, stamp)


def _record(opcode: int, body: bytes) -> bytes:
    """Return one MCAP record: opcode, length, body."""
    return struct.pack('<BQ', opcode, len(body)) + body


def _mcap_string(text: str) -> bytes:
    data = text.encode()
    return struct.pack('<I', len(data)) + data


def write_decompression_bomb(path: str | Path, uncompressed_bytes: int) -> None:
    """
    Write an MCAP file whose one zstd chunk holds ``uncompressed_bytes`` zeros.

    The zstd frame declares its content size (so that zstandard would allocate all of it at
    once) and so does the chunk record; 600 MB of zeros compress to about 20 kB.
    """
    import zstandard

    piece = bytes(1 << 20)
    compressor = zstandard.ZstdCompressor().compressobj(size=uncompressed_bytes)
    parts, left = [], uncompressed_bytes
    while left > 0:
        parts.append(compressor.compress(piece[:min(left, len(piece))]))
        left -= len(piece)
    parts.append(compressor.flush())
    data = b''.join(parts)
    chunk = (struct.pack('<QQQI', START_NS, START_NS, uncompressed_bytes, 0)
             + _mcap_string('zstd') + struct.pack('<Q', len(data)) + data)
    with open(path, 'wb') as stream:
        stream.write(MCAP_MAGIC)
        stream.write(_record(0x01, _mcap_string('ros2') + _mcap_string('bomb')))
        stream.write(_record(0x06, chunk))
        stream.write(_record(0x0F, struct.pack('<I', 0)))  # data end
        stream.write(_record(0x02, struct.pack('<QQI', 0, 0, 0)))  # footer
        stream.write(MCAP_MAGIC)
