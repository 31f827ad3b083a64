"""
The layout of the node's MCAP logs: metadata records, topic roles, message fields; no ROS.

The node (:mod:`mount_analysis.ros.recorder`) makes a log self-describing with MCAP metadata
records, built here by :func:`info_metadata` and :func:`model_metadata` and read back by
:func:`recorded_models` and :func:`topic_roles`:

``mount_analysis/info`` (once)
    ``schema`` (``mount_analysis/recording/1``), ``package``, ``version``, ``node``,
    ``started_ns``, and the topics by role: ``torque_topic``, ``response_topic``,
    ``mount_force_prefix`` (mount ``<name>`` publishes on ``<prefix><name>/force``),
    ``modes_topic``, ``diagnostics_topic``.
``mount_analysis/model`` (at the start and after every accepted parameter change; stored as
``mount_analysis/model#2``, ``#3``, ...)
    ``time_ns`` (node clock), ``reason`` (``start`` or ``parameter_change``), ``version``,
    ``parameters`` (JSON: the full flat parameter set), ``modes`` and ``tra`` (JSON documents
    ``mount_analysis/modes/1`` and ``mount_analysis/tra/1``) and, at the start,
    ``simulation_state`` (JSON: ``state`` [q, dq/dt], ``held_force`` and ``previous_stamp_ns``).
``mount_analysis/reset`` (at every ``~/reset``)
    ``time_ns``.

The analyses of a log build on this module: :mod:`mount_analysis.logs.summary`,
:mod:`mount_analysis.logs.check` and :mod:`mount_analysis.logs.frf_estimate`.
"""

from __future__ import annotations

from dataclasses import dataclass
import json
from typing import Any, Mapping, Optional

from mount_analysis.logs.reader import Log
from mount_analysis.params import Configuration, configuration_from_parameters
from mount_analysis.params import ParameterError, parameters_from_configuration
from mount_analysis.simulation import Simulation


SUMMARY_SCHEMA = 'mount_analysis/replay/1'
RECORDING_SCHEMA = 'mount_analysis/recording/1'
INFO_RECORD = 'mount_analysis/info'
MODEL_RECORD = 'mount_analysis/model'
MODEL_PARAMETERS_KEY = 'parameters'  # the model record's entry that holds the parameters
RESET_RECORD = 'mount_analysis/reset'
WRENCH_TYPE = 'geometry_msgs/msg/WrenchStamped'
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'


class ReplayError(ValueError):
    """
    A log lacks what an analysis needs (model metadata, topics, samples); says what.

    The message does not name the analysis: the caller does (``replay --check: ...``).
    """


def state_document(simulation: Simulation) -> dict[str, Any]:
    """Return a simulation's state as the ``simulation_state`` metadata document."""
    return {'state': simulation.state.tolist(), 'held_force': simulation.held_force.tolist(),
            'previous_stamp_ns': simulation.previous_stamp_ns}


def info_metadata(version: str, node: str, started_ns: int,
                  topics: Mapping[str, str]) -> dict[str, str]:
    """
    Return the ``mount_analysis/info`` record.

    Parameters
    ----------
    version : str
        The package version.
    node : str
        Fully qualified node name.
    started_ns : int
        Node clock at the start of the recording (ns).
    topics : mapping of str to str
        Topic names by role: ``torque_topic``, ``response_topic``, ``mount_force_prefix``,
        ``modes_topic``, ``diagnostics_topic``.

    Returns
    -------
    dict of str to str

    """
    record = {'schema': RECORDING_SCHEMA, 'package': 'mount_analysis', 'version': version,
              'node': node, 'started_ns': str(int(started_ns))}
    record.update({key: str(value) for key, value in topics.items()})
    return record


def model_parameters(config: Configuration) -> str:
    """Return the ``parameters`` entry of a model record: the model's parameters as JSON."""
    return json.dumps(parameters_from_configuration(config))


def model_metadata(config: Configuration, documents: Mapping[str, Any], time_ns: int,
                   reason: str, version: str,
                   simulation: Optional[Simulation] = None) -> dict[str, str]:
    """
    Return a ``mount_analysis/model`` record: parameters, documents and time, as JSON strings.

    Parameters
    ----------
    config : Configuration
        The model in force from ``time_ns`` on.
    documents : mapping of str to dict
        ``modes`` and ``tra`` documents (or ``{'error': text}`` when an analysis failed).
    time_ns : int
        Node clock when the model took effect (ns).
    reason : str
        ``start`` or ``parameter_change``.
    version : str
        The package version.
    simulation : Simulation, optional
        When given, its state is stored (``simulation_state``) so that a recording started
        mid-run can be re-simulated.

    Returns
    -------
    dict of str to str

    """
    record = {'time_ns': str(int(time_ns)), 'reason': reason, 'version': version,
              MODEL_PARAMETERS_KEY: model_parameters(config)}
    record.update({key: json.dumps(value) for key, value in documents.items()})
    if simulation is not None:
        record['simulation_state'] = json.dumps(state_document(simulation))
    return record


@dataclass(frozen=True)
class ModelRecord:
    """
    One ``mount_analysis/model`` record, parsed.

    Attributes
    ----------
    time_ns : int
        When the model took effect (node clock, ns).
    reason : str
        ``start`` or ``parameter_change``.
    parameters : dict
        The flat parameter set.
    config : Configuration
        The model built from ``parameters``.
    documents : dict
        The recorded ``modes`` and ``tra`` documents (those present).
    simulation_state : dict or None
        ``state``, ``held_force``, ``previous_stamp_ns`` at the start, if recorded.

    """

    time_ns: int
    reason: str
    parameters: dict[str, Any]
    config: Configuration
    documents: dict[str, Any]
    simulation_state: Optional[dict[str, Any]]


def recorded_models(log: Log) -> tuple[list[ModelRecord], list[str]]:
    """
    Return the model records of a log in time order, and the problems met reading them.

    Parameters
    ----------
    log : Log
        From :func:`mount_analysis.logs.reader.read_log`.

    Returns
    -------
    tuple of (list of ModelRecord, list of str)
        A record that cannot be parsed or validated is skipped and named in the problems.

    """
    records, problems = [], []
    for index, data in enumerate(log.metadata_records(MODEL_RECORD), start=1):
        try:
            parameters = json.loads(data[MODEL_PARAMETERS_KEY])
            config = configuration_from_parameters(parameters)
            documents = {key: json.loads(data[key]) for key in ('modes', 'tra') if key in data}
            state = json.loads(data['simulation_state']) if 'simulation_state' in data else None
            records.append(ModelRecord(int(data.get('time_ns', 0)), data.get('reason', ''),
                                       parameters, config, documents, state))
        except (KeyError, ValueError, TypeError, ParameterError) as error:
            problems.append(f'model record {index} ({MODEL_RECORD}) is unusable: {error}')
    records.sort(key=lambda record: record.time_ns)
    return records, problems


@dataclass(frozen=True)
class TopicRoles:
    """
    The log's topics by role (empty string: not found).

    Attributes
    ----------
    torque : str
        The torque input.
    response : str
        ``~/response``.
    mount_force_prefix : str
        Mount ``<name>`` is on ``<prefix><name>/force``.

    """

    torque: str
    response: str
    mount_force_prefix: str

    def mount_topic(self, name: str) -> str:
        """Return the force topic of mount ``name``."""
        return f'{self.mount_force_prefix}{name}/force'


def topic_roles(log: Log) -> TopicRoles:
    """
    Return the topics by role: from ``mount_analysis/info``, else guessed from the types.

    Parameters
    ----------
    log : Log
        A read log.

    Returns
    -------
    TopicRoles

    """
    info = log.metadata.get(INFO_RECORD, {})
    if 'torque_topic' in info and 'response_topic' in info:
        return TopicRoles(info['torque_topic'], info['response_topic'],
                          info.get('mount_force_prefix', ''))
    wrenches = [c.topic for c in log.channels.values()
                if c.type_name == WRENCH_TYPE and '/mounts/' not in c.topic]
    joints = [c.topic for c in log.channels.values() if c.type_name == JOINT_STATE_TYPE]
    response = joints[0] if len(joints) == 1 else ''
    prefix = response.rsplit('/', 1)[0] + '/mounts/' if response else ''
    return TopicRoles(wrenches[0] if len(wrenches) == 1 else '', response, prefix)


def xyz_values(xyz: Any) -> list[float]:
    """Return a Vector3-like message as ``[x, y, z]``."""
    return [float(xyz.x), float(xyz.y), float(xyz.z)]


def wrench_values(message: Any) -> list[float]:
    """Return a WrenchStamped message as ``[force; torque]`` (6 floats)."""
    return xyz_values(message.wrench.force) + xyz_values(message.wrench.torque)


def decoded_messages(log: Log, topic: str) -> list[tuple[int, int, Any]]:
    """Return a topic's decoded messages (none when the topic is empty or not in the log)."""
    if not topic or topic not in log.messages:
        return []
    return log.decoded(topic)


def count_problem(simulated: int, recorded: int, truncated: bool, what: str,
                  problems: list[str], notes: list[str]) -> None:
    """Report a count mismatch; one message short at the end of a truncated log is normal."""
    if simulated == recorded:
        return
    text = f'{simulated} torque messages were accepted in the re-simulation, {recorded} {what} ' \
        'are recorded'
    if truncated and 0 < simulated - recorded <= 1:
        notes.append(text + ' (the file was cut between them)')
    else:
        problems.append(text)
