"""
``mount-analysis animate CONFIG --mode N [--damped] --out mode.gif``: a mode shape in 3-D.

``--all`` animates the six modes in a grid instead. The GIF shows one period of each mode,
slowed down, with the powertrain box, the mounts along their compression axes, the dampers
placed elsewhere, the TRA (green when decoupled, orange when not) and the principal axes; see
:mod:`mount_analysis.output.scene`. Matplotlib is imported only when the command runs.
"""

from __future__ import annotations

import argparse
import math
import os

from mount_analysis.analysis import analyse
from mount_analysis.cli.common import add_config_argument, CliError, EXIT_OK
from mount_analysis.cli.common import positive_int, print_warnings
from mount_analysis.params import load_configuration

HELP = '3-D animation of a mode shape (GIF), or of all six'
MAX_FRAMES = 400


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``animate``."""
    add_config_argument(parser)
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument('--mode', type=int, choices=range(1, 7), metavar='N',
                       help='mode number 1..6, ascending natural frequency')
    which.add_argument('--all', action='store_true', help='all six modes in a grid')
    parser.add_argument('--damped', action='store_true',
                        help='the complex (damped) modes instead of the undamped ones')
    parser.add_argument('--out', required=True, metavar='FILE.gif', help='GIF to write')
    parser.add_argument('--frames', type=positive_int, default=24, metavar='N',
                        help='frames per period (default 24)')
    parser.add_argument('--fps', type=positive_int, default=12, metavar='N',
                        help='frames per second of the GIF (default 12)')


def run(args: argparse.Namespace) -> int:
    """Write a 3-D animation of one mode shape, or of all six, as a GIF."""
    from mount_analysis.output.animation import motions, write_animation

    if args.frames > MAX_FRAMES:
        raise CliError(f'--frames: at most {MAX_FRAMES}, got {args.frames}')
    if not args.out.lower().endswith('.gif'):
        raise CliError(f'--out {args.out}: the animation is a GIF: give a FILE.gif')
    if os.path.isdir(args.out):
        raise CliError(f'--out {args.out}: is a directory')
    config = load_configuration(args.config)
    numbers = list(range(1, 7)) if args.all else [args.mode]
    sign = -1 if args.damped else 1
    scene, mode_motions = motions(analyse(config), [sign * n for n in numbers])
    for motion in mode_motions:
        if not (math.isfinite(motion.frequency_hz) and motion.frequency_hz > 0.0):
            raise CliError(f'{motion.label}: a rigid-body (zero-frequency) mode has no period '
                           'to animate')
    try:
        write_animation(scene, mode_motions, args.out, args.frames, args.fps)
    except OSError as error:
        raise CliError(f'--out {args.out}: cannot write: {error.strerror or error}') from None
    print_warnings(config)
    for motion in mode_motions:
        print(motion.label)
    print(f'animation written to {args.out}')
    return EXIT_OK
