"""
The ``replay`` executable: summarise, check, analyse and republish an MCAP log of the node.

Usage (also as ``mount-analysis replay FILE.mcap ...``)::

    python -m mount_analysis.cli.replay FILE.mcap [--json] [--check] [--frf PLOT.png]
                                    [--publish [--rate R] [--topics T ...]] [--ros-args ...]

- the summary (``mount_analysis/replay/1``: topics, types, counts, time span, model,
  truncation, problems) as text, or with ``--json`` as one JSON document that also holds the
  ``check`` and ``frf`` results;
- ``--check`` re-simulates the recorded torque through the recorded model
  (:func:`mount_analysis.logs.check.check`, streaming: its memory does not grow with the
  log) and reports the largest deviation from the recorded response; a log without torque
  messages has nothing to check (a warning, exit 0);
- ``--frf PLOT.png`` estimates the torque-to-response FRF (H1 with coherence) and compares it
  with the model's FRF in a six-panel plot;
- ``--publish`` (needs ROS) republishes the recorded topics, CDR bytes as recorded, with their
  recorded QoS and their original timing scaled by ``--rate``.

Progress goes to stderr (tqdm) for long files.  Exit status: 0 ok (also for a truncated log or
one without model metadata, with a warning), 1 when ``--check`` finds a deviation above
``--tolerance``, 2 when the file is unusable (missing, not an MCAP file) or a requested
analysis cannot be made (``--check``/``--frf`` without model metadata).  Only ``--publish``
imports rclpy.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from typing import Any, Optional, Sequence

import yaml

from mount_analysis.cli.common import positive_float
from mount_analysis.documents import json_ready
from mount_analysis.logs.check import check
from mount_analysis.logs.format import ReplayError
from mount_analysis.logs.frf_estimate import estimate_frf
from mount_analysis.logs.summary import summary
from mount_analysis.output.plots import frf_comparison_figure
from mount_analysis.logs.reader import Log, LogError, read_log

PROG = 'replay'
HELP = 'summarise, check, FRF-analyse or republish an MCAP log of the node'
EXIT_OK = 0
EXIT_MISMATCH = 1
EXIT_UNUSABLE = 2
PROGRESS_MIN_BYTES = 16 * 1024 * 1024
DEFAULT_DEPTH = 1000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """
    Add the replay options to a parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The ``replay`` parser or the CLI's ``replay`` sub-parser.

    """
    parser.add_argument('file', metavar='FILE.mcap',
                        help='MCAP log recorded by the node; it holds the model, so no CONFIG '
                             'parameters file is needed')
    parser.add_argument('--json', action='store_true',
                        help='print one JSON document (mount_analysis/replay/1) instead of text')
    parser.add_argument('--check', action='store_true',
                        help='re-simulate the recorded torque through the recorded model and '
                             'report the largest deviation from the recorded response')
    parser.add_argument('--tolerance', type=positive_float, default=1e-9, metavar='REL',
                        help='largest relative deviation --check accepts (default 1e-9)')
    parser.add_argument('--frf', metavar='PLOT.png',
                        help='estimate the torque-to-response FRF (H1, coherence), compare it '
                             'with the model and write the six-panel plot')
    parser.add_argument('--f-min', type=positive_float, metavar='HZ',
                        help='lowest frequency of --frf (default: analysis.band_hz of the log)')
    parser.add_argument('--f-max', type=positive_float, metavar='HZ',
                        help='highest frequency of --frf (default: analysis.band_hz of the log)')
    parser.add_argument('--segment', type=int, metavar='N',
                        help='samples per Welch segment of --frf (default: a power of two '
                             'giving at least four segments)')
    parser.add_argument('--publish', action='store_true',
                        help='republish the recorded topics with their timing (needs ROS)')
    parser.add_argument('--rate', type=positive_float, default=1.0, metavar='R',
                        help='--publish speed factor (2: twice as fast; default 1)')
    parser.add_argument('--topics', nargs='+', metavar='TOPIC',
                        help='--publish only these topics (default: all)')
    parser.add_argument('--delay', type=float, default=1.0, metavar='S',
                        help='--publish: wait up to this long for every topic to have a '
                        'subscriber before starting (default 1 s)')
    parser.add_argument('--no-progress', action='store_true',
                        help='no progress bar on stderr')


# -- reading -------------------------------------------------------------------------------


def _read(path: str, keep_messages: bool, progress: bool) -> Log:
    """Read the log, with a tqdm bar on stderr for long files."""
    size = os.path.getsize(path)
    bar = None
    if progress and size >= PROGRESS_MIN_BYTES:
        from tqdm import tqdm

        bar = tqdm(total=size, unit='B', unit_scale=True, desc='reading', file=sys.stderr)

    def report(done: int, total: int) -> None:
        bar.update(done - bar.n)

    try:
        return read_log(path, topics=None if keep_messages else [],
                        progress=report if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()


# -- output --------------------------------------------------------------------------------


def _seconds(document: dict[str, Any], time_ns: int) -> str:
    start = document['start_ns']
    return f'{(time_ns - start) * 1e-9:+.3f} s' if start is not None else f'{time_ns} ns'


def summary_text(document: dict[str, Any]) -> str:
    """
    Return the summary document as readable text.

    Parameters
    ----------
    document : dict
        From :func:`mount_analysis.logs.summary.summary`.

    Returns
    -------
    str

    """
    state = ('TRUNCATED (no footer; read up to byte '
             f'{document["bytes_read"]} of {document["file_size"]})'
             if document['truncated'] else 'complete')
    lines = [f'{document["file"]}: {document["profile"] or "no"} profile, {state}',
             f'{document["message_count"]} messages over {document["duration_s"]:.3f} s']
    width = max([len(t['topic']) for t in document['topics']] + [5])
    lines.append('topics:')
    for topic in document['topics']:
        lines.append(f'  {topic["topic"]:<{width}}  {topic["type"]:<34} {topic["count"]:>9}'
                     f'  ({topic["schema_encoding"]}/{topic["message_encoding"]})')
    model = document['model']
    if model is None:
        lines.append('model: none recorded')
    else:
        lines.append(f'model: mount_analysis {model["version"]}, '
                     f'{len(model["mount_names"])} mounts ({", ".join(model["mount_names"])}), '
                     f'damping {model["damping_model"]}, '
                     f'{len(model["changes"])} parameter change(s)')
        for change in model['changes']:
            values = ', '.join(f'{key}={value}' for key, value in change['changed'].items())
            lines.append(f'  {_seconds(document, change["time_ns"])}: {values or "no change"}')
    for problem in document['problems']:
        lines.append(f'warning: {problem}')
    return '\n'.join(lines)


def check_text(result: dict[str, Any]) -> str:
    """Return the ``--check`` result as text."""
    deviation = result['max_abs_deviation']
    dropped = sum(result['dropped'].values())
    lines = [
        f'check: {result["messages"]} torque messages, {result["accepted"]} accepted, '
        f'{dropped} dropped, {result["compared"]} responses compared',
        f'  largest deviation: position {deviation["position"]:.3g}, velocity '
        f'{deviation["velocity"]:.3g}, effort {deviation["effort"]:.3g}, mount wrench '
        f'{deviation["mount_wrench"]:.3g} (SI)',
        f'  largest relative deviation {result["max_relative_deviation"]:.3g} '
        f'(tolerance {result["tolerance"]:g}): '
        + ('OK, the log re-simulates to round-off' if result['ok'] else 'MISMATCH')]
    lines += [f'  problem: {problem}' for problem in result['problems']]
    lines += [f'  note: {note}' for note in result.get('notes', [])]
    return '\n'.join(lines)


def frf_text(document: dict[str, Any], plot: str) -> str:
    """Return the ``--frf`` figures as text."""
    low, high = document['band_hz']
    lines = [f'frf: H1 over {low:g}-{high:g} Hz ({document["frequencies"]} frequencies), '
             f'{document["samples"]} samples at {document["sample_rate_hz"]:.6g} Hz, '
             f'segment {document["segment"]}; counted where coherence > '
             f'{document["coherence_threshold"]:g}']
    for name, figures in document['dofs'].items():
        if figures['zero']:
            lines.append(f'  {name:<8} model FRF ~0')
        else:
            lines.append(f'  {name:<8} max relative error {figures["max_relative_error"]:.2%}, '
                         f'error/peak {figures["max_error_of_peak"]:.2%}, min coherence '
                         f'{figures["min_coherence"]:.4f}')
    lines += [f'  warning: {problem}' for problem in document['problems']]
    lines.append(f'  plot written to {plot}')
    return '\n'.join(lines)


def _error(message: str) -> None:
    print(f'{PROG}: error: {message}', file=sys.stderr)


def _warn(message: str) -> None:
    print(f'{PROG}: warning: {message}', file=sys.stderr)


# -- publishing ----------------------------------------------------------------------------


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


def qos_from_yaml(text: str) -> Any:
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

    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    try:
        profiles = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        profiles = None
    profile = profiles[0] if isinstance(profiles, list) and profiles else {}
    profile = profile if isinstance(profile, dict) else {}
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max(int(profile.get('depth') or DEFAULT_DEPTH), 1),
        reliability=ReliabilityPolicy.BEST_EFFORT
        if profile.get('reliability') == 'best_effort' else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if profile.get('durability') == 'transient_local' else DurabilityPolicy.VOLATILE)


def publish(log: Log, rate: float, topics: Optional[Sequence[str]], delay: float,
            ros_args: Sequence[str]) -> int:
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

    Returns
    -------
    int
        Exit status: 0, 2 when a requested topic is not in the log or not publishable.

    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    wanted = list(log.channels) if topics is None else list(topics)
    missing = [topic for topic in wanted if topic not in log.channels]
    if missing:
        _error(f'--topics: not in the log: {", ".join(missing)}')
        return EXIT_UNUSABLE
    rclpy.init(args=[PROG, *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('mount_analysis_replay')
    publishers = {}
    try:
        for topic in wanted:
            channel = log.channels[topic]
            try:
                publishers[topic] = node.create_publisher(
                    message_class(channel.type_name), topic, qos_from_yaml(channel.qos))
            except LookupError as error:
                if topics is not None:
                    _error(f'--topics: {topic}: {error}')
                    return EXIT_UNUSABLE
                _warn(f'{topic} is not republished: {error}')
        end = time.monotonic() + max(delay, 0.0)
        while time.monotonic() < end and not all(
                publisher.get_subscription_count() > 0 for publisher in publishers.values()):
            rclpy.spin_once(node, timeout_sec=0.05)
        sent = _send(log, publishers, rate)
        for publisher in publishers.values():
            publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=2.0))
        print(f'republished {sent} messages on {len(publishers)} topics at rate {rate:g}',
              file=sys.stderr)
    except KeyboardInterrupt:
        _warn('interrupted')
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


def _send(log: Log, publishers: dict[str, Any], rate: float) -> int:
    """Publish the kept messages of the given topics in log-time order, in real time."""
    start_wall, first, sent = time.monotonic(), None, 0
    for message in log.iter_messages():
        publisher = publishers.get(message.channel.topic)
        if publisher is None:
            continue
        if first is None:
            first = message.log_time_ns
        due = start_wall + (message.log_time_ns - first) * 1e-9 / rate
        wait = due - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        publisher.publish(message.data)
        sent += 1
    return sent


# -- entry points --------------------------------------------------------------------------


def run(args: argparse.Namespace) -> int:
    """
    Summarise, check, FRF-analyse or republish an MCAP log of the mount_analysis node.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by a parser with :func:`add_arguments`.

    Returns
    -------
    int
        The exit status (see the module docstring).

    """
    if args.topics and not args.publish:
        _error('--topics is an option of --publish')
        return EXIT_UNUSABLE
    try:
        log = _read(args.file, bool(args.frf or args.publish), not args.no_progress)
    except (LogError, OSError) as error:
        _error(f'{args.file}: {getattr(error, "strerror", None) or error}')
        return EXIT_UNUSABLE
    document = summary(log)
    if not args.json:
        print(summary_text(document))
    elif document['problems']:
        for problem in document['problems']:
            _warn(problem)
    status = EXIT_OK
    if args.check:
        try:
            result = check(log, args.tolerance)
        except ReplayError as error:
            _error(str(error))
            status = EXIT_UNUSABLE
        else:
            document['check'] = result
            if result['nothing_to_check']:
                _warn(result['notes'][0])
            elif not args.json:
                print(check_text(result))
            if not result['ok']:
                status = EXIT_MISMATCH
    if args.frf:
        status = max(status, _frf(args, log, document))
    if args.json:
        json.dump(json_ready(document), sys.stdout, allow_nan=False)
        sys.stdout.write('\n')
    if args.publish and status != EXIT_UNUSABLE:
        sys.stdout.flush()
        status = max(status, publish(log, args.rate, args.topics, args.delay,
                                     getattr(args, 'ros_args', [])))
    return status


def _frf(args: argparse.Namespace, log: Log, document: dict[str, Any]) -> int:
    """Run ``--frf``: estimate, plot, report; return the exit status."""
    band = None
    if args.f_min is not None or args.f_max is not None:
        records = document['model']['parameters'] if document['model'] else {}
        default = records.get('analysis.band_hz', [1.0, 50.0])
        band = (args.f_min or default[0], args.f_max or default[1])
    try:
        estimate = estimate_frf(log, band, args.segment)
    except ReplayError as error:
        _error(str(error))
        return EXIT_UNUSABLE
    figure = frf_comparison_figure(
        estimate, f'{os.path.basename(args.file)}: FRF estimated from the log (H1) vs the model')
    try:
        figure.savefig(args.frf, format='png', dpi=110)
    except OSError as error:
        _error(f'--frf {args.frf}: cannot write: {error.strerror or error}')
        return EXIT_UNUSABLE
    document['frf'] = estimate.document()
    if not args.json:
        print(frf_text(document['frf'], args.frf))
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """Return the ``replay`` argument parser."""
    parser = argparse.ArgumentParser(prog=PROG, description=run.__doc__)
    add_arguments(parser)
    return parser


def main(args: Optional[Sequence[str]] = None) -> int:
    """
    Run the ``replay`` executable; return the exit status.

    Parameters
    ----------
    args : sequence of str, optional
        Arguments without the program name (default ``sys.argv[1:]``); anything from
        ``--ros-args`` on goes to rclpy (``--publish``).

    Returns
    -------
    int
        0 ok, 1 ``--check`` mismatch, 2 unusable input.

    """
    argv = list(sys.argv[1:] if args is None else args)
    ros_args: list[str] = []
    if '--ros-args' in argv:
        index = argv.index('--ros-args')
        argv, ros_args = argv[:index], argv[index:]
    try:
        parsed = build_parser().parse_args(argv)
    except SystemExit as exit_request:
        return exit_request.code if isinstance(exit_request.code, int) else EXIT_UNUSABLE
    parsed.ros_args = ros_args
    try:
        return run(parsed)
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
