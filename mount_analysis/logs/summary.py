"""
The summary of a recorded log: topics, counts, time span, models and their changes (no ROS).

:func:`summary` makes the ``mount_analysis/replay/1`` document from the metadata records that
:mod:`mount_analysis.logs.format` defines.
"""

from __future__ import annotations

from typing import Any, Mapping


from mount_analysis.logs.reader import Log
from mount_analysis.logs.format import INFO_RECORD, MODEL_RECORD, recorded_models, SUMMARY_SCHEMA


def _changed(before: Mapping[str, Any], after: Mapping[str, Any]) -> dict[str, Any]:
    return {key: after.get(key) for key in sorted(set(before) | set(after))
            if before.get(key) != after.get(key)}


def summary(log: Log) -> dict[str, Any]:
    """
    Return the ``mount_analysis/replay/1`` summary of a log.

    Parameters
    ----------
    log : Log
        A read log (complete or truncated).

    Returns
    -------
    dict
        ``file``, ``profile``, ``library``, ``topics`` (topic, type, encodings, count,
        offered QoS), ``message_count``, ``start_ns``, ``end_ns``, ``duration_s``,
        ``truncated``, ``bytes_read``, ``file_size``, ``metadata`` (record names),
        ``recording`` (the info record), ``model`` (None without model metadata, else the
        version, the start parameters, mount names, damping model and the list of parameter
        changes with their times and changed values) and ``problems``.

    """
    records, problems = recorded_models(log)
    model = None
    if records:
        first = records[0]
        changes, previous = [], first.parameters
        for record in records[1:]:
            changes.append({'time_ns': record.time_ns, 'reason': record.reason,
                            'changed': _changed(previous, record.parameters)})
            previous = record.parameters
        model = {
            'version': log.metadata_records(MODEL_RECORD)[0].get('version', ''),
            'time_ns': first.time_ns,
            'mount_names': list(first.config.system.mount_names),
            'damping_model': first.config.system.damping_model,
            'parameters': first.parameters,
            'changes': changes,
            'documents': sorted(first.documents),
        }
    else:
        problems.append(f'the log has no usable model metadata ({MODEL_RECORD}): it is not a '
                        'mount_analysis recording or the model was not recorded')
    return {
        'schema': SUMMARY_SCHEMA,
        'file': log.path,
        'profile': log.profile,
        'library': log.library,
        'topics': [{'topic': c.topic, 'type': c.type_name, 'schema_encoding': c.schema_encoding,
                    'message_encoding': c.message_encoding, 'count': c.count,
                    'offered_qos_profiles': c.qos}
                   for c in log.channels.values()],
        'message_count': log.message_count,
        'start_ns': log.start_ns,
        'end_ns': log.end_ns,
        'duration_s': log.duration_s,
        'truncated': log.truncated,
        'bytes_read': log.bytes_read,
        'file_size': log.file_size,
        'metadata': list(log.metadata),
        'recording': log.metadata.get(INFO_RECORD),
        'model': model,
        'problems': list(log.problems) + problems,
    }
