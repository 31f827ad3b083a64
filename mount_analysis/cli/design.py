"""
The ``mount-analysis decouple`` and ``mount-analysis identify`` commands.

``mount-analysis decouple CONFIG [--vary SPEC ...] [--tie NAME=[-]OTHER ...] [--json]
[--out NEW.yaml]`` and ``mount-analysis identify CONFIG --measured-hz F ... [--measured-zeta Z
...] [--frequencies undamped|natural|damped] [--shapes SHAPES.json] --vary SPEC ... [--tie
...] [--json] [--out NEW.yaml]``. The variable specifications are those of
:mod:`mount_analysis.design.variables`; the solvers are :mod:`mount_analysis.design.decouple` and
:mod:`mount_analysis.design.identify`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Callable

from mount_analysis.design.measurements import FREQUENCY_KINDS, load_shapes
from mount_analysis.design.specs import DesignError
from mount_analysis.cli.common import add_config_argument, add_json_argument, EXIT_COUPLED
from mount_analysis.cli.common import EXIT_OK, print_json, print_warnings
from mount_analysis.output.summaries import decouple_text, identify_text
from mount_analysis.params import Configuration, load_configuration, ParameterError

DECOUPLE_HELP = 'find the smallest design change that decouples the TRA'
IDENTIFY_HELP = 'fit parameters to measured natural frequencies (model updating)'
VARY_HELP = ('design variable and bounds: NAME=LOW:HIGH (SI units; a signed %% is relative, '
             'e.g. NAME=-5%%:+5%%), NAME~5%% or NAME~0.01 (+- around the current value), or '
             'NAME alone (default range); NAME like mounts.m1.position[2], '
             'mounts.m1.damper_position[1], mounts.m1.orientation_deg[0], '
             'mounts.m1.stiffness_ratio, mounts.m1.stiffness_scale, body.inertia[0], body.mass')
# The arguments of identify_document that its errors name, and the options that give them.
IDENTIFY_OPTIONS = {'measured_hz': '--measured-hz', 'measured_zeta': '--measured-zeta',
                    'frequencies': '--frequencies', 'variable_specs': '--vary'}
TIE_HELP = ('tie NAME to another variable, equal or negated, e.g. '
            'mounts.m2.position[1]=-mounts.m1.position[1]')


def _variable_arguments(parser: argparse.ArgumentParser, required: bool) -> None:
    parser.add_argument('--vary', nargs='+', action='extend', default=[], metavar='SPEC',
                        required=required, help=VARY_HELP)
    parser.add_argument('--tie', nargs='+', action='extend', default=[], metavar='NAME=EXPR',
                        help=TIE_HELP)
    parser.add_argument('--out', metavar='NEW.yaml',
                        help='write the new design as a full parameters file')


def _specs(args: argparse.Namespace) -> list[str]:
    for spec in args.vary:
        if '=' in spec and ':' not in spec.split('=', 1)[1]:
            raise ParameterError(f'--vary {spec}', 'is a tie: give it with --tie')
    for spec in args.tie:
        if '=' not in spec or ':' in spec.split('=', 1)[1]:
            raise ParameterError(f'--tie {spec}', 'must be NAME=OTHER or NAME=-OTHER')
    if args.tie and not args.vary:
        raise ParameterError('--tie', 'needs --vary (the variables the ties follow)')
    return list(args.vary) + list(args.tie)


def _write_out(document: dict[str, Any], path: str | None, command: str) -> None:
    from mount_analysis.design.decouple import result_yaml

    if not path:
        return
    try:
        Path(path).write_text(result_yaml(document, command), encoding='utf-8')
    except OSError as error:
        raise ParameterError(f'--out {path}', f'cannot write: {error.strerror or error}') \
            from None


def _print_result(args: argparse.Namespace, config: Configuration, document: dict[str, Any],
                  text: Callable[[dict[str, Any]], str], out_note: str) -> None:
    """Print the document (--json), or the warnings, its text and, with --out, ``out_note``."""
    if args.json:
        print_json(document)
        return
    print_warnings(config)
    print(text(document))
    if args.out:
        print(out_note)


def add_decouple_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``decouple`` to its sub-parser ``parser``."""
    add_config_argument(parser)
    _variable_arguments(parser, required=False)
    add_json_argument(parser)


def run_decouple(args: argparse.Namespace) -> int:
    """
    Find the smallest change of the design variables that decouples the TRA.

    Without --vary: decouple.variables of CONFIG, or the defaults (the damper y, z of the
    most damped mounts for non-proportional damping, else every spring z, +-50 mm). Exit
    status 0 when decoupled, 1 when not (the best design found is still reported; --out is
    written only when decoupled), 2 for bad input.
    """
    # The solvers (scipy.optimize) are imported by the commands that run them, not at start-up.
    from mount_analysis.design.decouple import decouple_document

    config = load_configuration(args.config)
    specs = _specs(args) or list(config.node.decouple.variables)
    document = decouple_document(config, specs, source=args.config)
    if document['success']:
        _write_out(document, args.out, 'decouple')
    _print_result(args, config, document, decouple_text,
                  f'wrote {args.out}' if document['success']
                  else f'{args.out} not written: not decoupled')
    return EXIT_OK if document['success'] else EXIT_COUPLED


def add_identify_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``identify`` to its sub-parser ``parser``."""
    add_config_argument(parser)
    parser.add_argument('--measured-hz', nargs='+', required=True, metavar='F',
                        help='measured natural frequencies (Hz), ascending, one per mode; '
                             '- or nan for a mode not measured (e.g. 4.17 5.66 6.47 8.76 - '
                             '12.47)')
    parser.add_argument('--measured-zeta', nargs='+', metavar='Z',
                        help='measured damping ratios (fractions), one per --measured-hz '
                             'entry, - for none; implies --frequencies damped')
    parser.add_argument('--frequencies', choices=FREQUENCY_KINDS,
                        help='model frequencies fitted: undamped (real eigensolution, the '
                             'default), damped (Im lambda/2 pi of the complex modes, as the '
                             'paper\'s Table 2; the default with --measured-zeta) or natural '
                             '(|lambda|/2 pi)')
    parser.add_argument('--shapes', metavar='SHAPES.json',
                        help='measured mode shapes for the pairing: a JSON list, one entry '
                             '(null or [x, y, z, theta_x, theta_y, theta_z]) per measured mode')
    _variable_arguments(parser, required=True)
    add_json_argument(parser)


def run_identify(args: argparse.Namespace) -> int:
    """
    Fit design variables to measured natural frequencies (and damping ratios).

    Measured modes are paired with model modes by shape (--shapes) or by order; a blank (-)
    skips a mode. Exit status 0, or 2 for bad input.
    """
    from mount_analysis.design.identify import identify_document

    config = load_configuration(args.config)
    shapes = load_shapes(args.shapes, len(args.measured_hz)) if args.shapes else None
    try:
        document = identify_document(config, _specs(args), args.measured_hz,
                                     args.measured_zeta, args.frequencies, shapes,
                                     source=args.config)
    except DesignError as error:  # name the option that gave the argument
        option = IDENTIFY_OPTIONS.get(error.parameter)
        if option is None:
            raise
        raise ParameterError(option, error.rule) from None
    _write_out(document, args.out, 'identify')
    _print_result(args, config, document, identify_text, f'wrote {args.out}')
    return EXIT_OK
