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
- ``--spectrogram PLOT.png`` draws the time-frequency map (short-time PSD) of the response and
  of each mount's force, with the model's damped natural frequencies marked
  (:mod:`mount_analysis.logs.spectrogram`);
- ``--publish`` (needs ROS) republishes the recorded topics, CDR bytes as recorded, with their
  recorded QoS and their original timing scaled by ``--rate``.

Progress goes to stderr (tqdm) for long files.  Exit status: 0 ok (also for a truncated log or
one without model metadata, with a warning), 1 when ``--check`` finds a deviation above
``--tolerance``, 2 when the file is unusable (missing, not an MCAP file) or a requested
analysis cannot be made (``--check``/``--frf`` without model metadata).  A FIFO, a device or a
directory is refused at once, and so is a chunk that would decompress to more than
:data:`mount_analysis.logs.chunk_bound.MAX_CHUNK_BYTES` (64 MiB; the node writes chunks of about
256 KiB).  Only ``--publish``
imports rclpy (:mod:`mount_analysis.ros.republish`).
"""

from __future__ import annotations

import argparse
import json
import os
import stat
import sys
from typing import Any, Optional, Sequence

from mount_analysis.cli.common import add_floor_argument, add_frequency_range_arguments
from mount_analysis.cli.common import missing_module_message, positive_float
from mount_analysis.documents import json_ready
from mount_analysis.logs.check import check
from mount_analysis.logs.format import ReplayError
from mount_analysis.logs.frf_estimate import estimate_frf
from mount_analysis.logs.summary import summary
from mount_analysis.output.summaries import replay_check_text, replay_frf_text
from mount_analysis.output.summaries import replay_summary_text
from mount_analysis.logs.reader import Log, LogError, read_log

PROG = 'replay'
HELP = 'summarise, check, FRF-analyse or republish an MCAP log of the node'
EXIT_OK = 0
EXIT_MISMATCH = 1
EXIT_UNUSABLE = 2
PROGRESS_MIN_BYTES = 16 * 1024 * 1024
DESCRIPTION = ('Summarise, check (re-simulate), FRF-analyse or republish an MCAP log recorded by '
               'the mount_analysis node. The log holds the model, so no parameters file is '
               'needed.')
EPILOG = (f'Exit status: {EXIT_OK} ok, {EXIT_MISMATCH} when --check finds a deviation above '
          f'--tolerance, {EXIT_UNUSABLE} for an unusable file. --publish needs ROS and takes '
          'ROS arguments at the end, e.g.: ros2 run mount_analysis replay run.mcap --publish '
          '--rate 2 --ros-args -r __ns:=/replayed')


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
    add_frequency_range_arguments(parser, 'the log', ' of --frf')
    add_floor_argument(parser)
    parser.add_argument('--segment', type=int, metavar='N',
                        help='samples per Welch segment of --frf (default: a power of two '
                             'giving at least four segments) and per segment of '
                             '--spectrogram (default 256, fewer for a short log)')
    parser.add_argument('--spectrogram', metavar='PLOT.png',
                        help='draw the time-frequency map of the response and of each mount\'s '
                             'force, the model\'s damped natural frequencies marked')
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
    """Read the log, with a tqdm bar on stderr for long files; refuse what is no file."""
    if not stat.S_ISREG(os.stat(path).st_mode):  # a FIFO would block, a device never end
        raise LogError('not a regular file (a FIFO, a device or a directory)')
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


def _error(message: str) -> None:
    print(f'{PROG}: error: {message}', file=sys.stderr)


def _warn(message: str) -> None:
    print(f'{PROG}: warning: {message}', file=sys.stderr)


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
        log = _read(args.file, bool(args.frf or args.publish or args.spectrogram),
                    not args.no_progress)
    except (LogError, OSError) as error:
        _error(f'{args.file}: {getattr(error, "strerror", None) or error}')
        return EXIT_UNUSABLE
    document = summary(log)
    if not args.json:
        print(replay_summary_text(document))
    elif document['problems']:
        for problem in document['problems']:
            _warn(problem)
    status = EXIT_OK
    if args.check:
        try:
            result = check(log, args.tolerance)
        except ReplayError as error:
            _error(f'--check: {error}')
            status = EXIT_UNUSABLE
        else:
            document['check'] = result
            if result['nothing_to_check']:
                _warn(result['notes'][0])
            elif not args.json:
                print(replay_check_text(result))
            if not result['ok']:
                status = EXIT_MISMATCH
    if args.frf:
        status = max(status, _frf(args, log, document))
    if args.spectrogram:
        status = max(status, _spectrogram(args, log, document))
    if args.json:
        json.dump(json_ready(document), sys.stdout, allow_nan=False)
        sys.stdout.write('\n')
    if args.publish and status != EXIT_UNUSABLE:
        sys.stdout.flush()
        status = max(status, _publish(args, log))
    return status


def _publish(args: argparse.Namespace, log: Log) -> int:
    """Run ``--publish`` (the one option that needs ROS); return the exit status."""
    from mount_analysis.ros.republish import publish, RepublishError

    try:
        publish(log, args.rate, args.topics, args.delay, getattr(args, 'ros_args', []), _warn)
    except RepublishError as error:
        _error(f'--publish: {error}')
        return EXIT_UNUSABLE
    return EXIT_OK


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
        _error(f'--frf: {error}')
        return EXIT_UNUSABLE
    from mount_analysis.output.plots import frf_comparison_figure, save_figure

    figure = frf_comparison_figure(
        estimate, f'{os.path.basename(args.file)}: FRF estimated from the log (H1) vs the model',
        args.floor)
    try:
        save_figure(figure, args.frf)
    except OSError as error:
        _error(f'--frf {args.frf}: cannot write: {error.strerror or error}')
        return EXIT_UNUSABLE
    document['frf'] = estimate.document()
    if not args.json:
        print(replay_frf_text(document['frf'], args.frf))
    return EXIT_OK


def _spectrogram(args: argparse.Namespace, log: Log, document: dict[str, Any]) -> int:
    """Run ``--spectrogram``: compute and draw the time-frequency map; return the status."""
    from mount_analysis.logs.spectrogram import log_spectrogram  # scipy.signal: only here
    from mount_analysis.output.force_plots import spectrogram_figure
    from mount_analysis.output.plots import save_figure

    try:
        result = log_spectrogram(log, args.segment)
    except ReplayError as error:
        _error(f'--spectrogram: {error}')
        return EXIT_UNUSABLE
    figure = spectrogram_figure(result, f'{os.path.basename(args.file)}: spectrogram')
    try:
        save_figure(figure, args.spectrogram)
    except OSError as error:
        _error(f'--spectrogram {args.spectrogram}: cannot write: {error.strerror or error}')
        return EXIT_UNUSABLE
    document['spectrogram'] = {'file': args.spectrogram, 'segment': result.segment,
                               'sample_rate_hz': result.sample_rate_hz,
                               'mounts': list(result.mount_forces)}
    if not args.json:
        print(f'spectrogram ({result.segment} samples per segment, '
              f'{result.frequency_hz[1]:.3g} Hz resolution) written to {args.spectrogram}')
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    """Return the ``replay`` argument parser."""
    parser = argparse.ArgumentParser(prog=PROG, description=DESCRIPTION, epilog=EPILOG)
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
    except ModuleNotFoundError as error:  # an optional module an option imports lazily
        message = missing_module_message(error)
        if message is None:
            raise
        _error(message)
        return EXIT_UNUSABLE
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK


if __name__ == '__main__':
    sys.exit(main())
