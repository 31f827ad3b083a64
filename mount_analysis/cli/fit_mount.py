"""
``mount-analysis fit-mount DATA.csv --maxwell N [--track] [--out PARAMS.yaml]``.

Reads a mount's measured dynamic stiffness (columns ``frequency_hz, stiffness_n_per_m,
loss_angle_deg``), fits k_a, c_a, N Maxwell branches and optionally an inertia track with
every parameter >= 0 (passive), prints the error at every point, and writes the mount's
parameters: with ``--config`` the whole parameters file with the mount replaced, else the
mount's branch parameters (k_a and c_a as a comment, to set in its stiffness and damping).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from mount_analysis.cli.common import CliError, EXIT_OK, print_json
from mount_analysis.design.mount_fit import COLUMNS, fit_mount, MountDataError, MountFit
from mount_analysis.design.mount_fit import read_mount_csv
from mount_analysis.output import tables
from mount_analysis.parameter_table import MAX_BRANCHES, MOUNT_NAMES_SPEC
from mount_analysis.params import load_configuration, mount_parameter_name, NODE_NAME
from mount_analysis.params import parameters_from_configuration, parameters_to_yaml

HELP = 'fit Maxwell branches and an inertia track to a mount\'s dynamic stiffness'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the fit-mount arguments."""
    parser.add_argument('data', metavar='DATA.csv',
                        help=f'measured dynamic stiffness, columns {", ".join(COLUMNS)}')
    parser.add_argument('--maxwell', type=int, required=True, metavar='N',
                        help='number of Maxwell branches (spring in series with a damper), '
                             f'0 to {MAX_BRANCHES} (the node\'s limit per mount)')
    parser.add_argument('--track', action='store_true',
                        help='add an inertia track [k_t, c_t, m_t] (hydraulic mount)')
    parser.add_argument('--mount', default='m1', metavar='NAME',
                        help='the mount the parameters are written for (default m1), a name '
                             'mount_names accepts')
    parser.add_argument('--config', metavar='CONFIG.yaml',
                        help='write the whole of CONFIG with the fitted mount replaced')
    parser.add_argument('--out', metavar='PARAMS.yaml', help='write the parameters file')
    parser.add_argument('--plot', metavar='FILE.png', help='plot data against the fit (PNG)')
    parser.add_argument('--json', action='store_true', help='print the fit as JSON')


def fit_document(fit: MountFit) -> dict[str, Any]:
    """Return ``mount_analysis/mount_fit/1``: the parameters and the error per point."""
    magnitude, angle = fit.point_errors()
    return {
        'schema': 'mount_analysis/mount_fit/1',
        'stiffness': fit.stiffness, 'damping': fit.damping,
        'maxwell_stiffness': fit.maxwell_stiffness.tolist(),
        'maxwell_damping': fit.maxwell_damping.tolist(), 'track': fit.track.tolist(),
        'rms_relative_error': fit.rms_error,
        'frequency_hz': fit.data.frequency_hz.tolist(),
        'magnitude_error_percent': magnitude.tolist(), 'loss_angle_error_deg': angle.tolist(),
    }


def _parameters(fit: MountFit, args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """Return the flat parameters to write and their header comment."""
    branches = {'maxwell_stiffness': fit.maxwell_stiffness.tolist(),
                'maxwell_damping': fit.maxwell_damping.tolist(), 'track': fit.track.tolist()}
    header = (f'# mount {args.mount} fitted by fit-mount to {args.data}: '
              f'k_a = {fit.stiffness:.6g} N/m, c_a = {fit.damping:.6g} N s/m, '
              f'rms error {100 * fit.rms_error:.3g} %\n')
    if args.config is None:
        return ({mount_parameter_name(args.mount, key): value
                 for key, value in branches.items()},
                header + '# set stiffness[0] = k_a and damping[0] = c_a of the mount\n')
    config = load_configuration(args.config)
    params = parameters_from_configuration(config)
    if args.mount not in config.system.mount_names:
        raise CliError(f'--mount {args.mount}: not a mount of {args.config} (mounts: '
                       f'{", ".join(config.system.mount_names)})')
    for key, value in branches.items():
        params[mount_parameter_name(args.mount, key)] = value
    for key, value in (('stiffness', fit.stiffness), ('damping', fit.damping)):
        rates = list(params[mount_parameter_name(args.mount, key)])
        rates[0] = value
        params[mount_parameter_name(args.mount, key)] = rates
    return params, header


def _print_fit(fit: MountFit) -> None:
    """Print the error at every point and the parameters."""
    magnitude, angle = fit.point_errors()
    model = fit.model(fit.data.omega)
    rows = [[f'{f:.4g}', f'{abs(d):.5g}', f'{abs(m):.5g}', f'{e:+.3g}',
             f'{np.degrees(np.angle(d)):.3f}', f'{np.degrees(np.angle(m)):.3f}', f'{a:+.3g}']
            for f, d, m, e, a in zip(fit.data.frequency_hz, fit.data.stiffness, model,
                                     magnitude, angle)]
    print(tables.Table.build(('f (Hz)', '|K*| data', '|K*| fit', 'error %', 'loss data',
                              'loss fit', 'error deg'), rows).text('  '))
    print(f'rms relative error: {100 * fit.rms_error:.4g} %')
    print(f'k_a = {fit.stiffness:.8g} N/m, c_a = {fit.damping:.8g} N s/m')
    for j, (k, c) in enumerate(zip(fit.maxwell_stiffness, fit.maxwell_damping)):
        print(f'Maxwell {j}: k = {k:.8g} N/m, c = {c:.8g} N s/m')
    if fit.track.size:
        print('track: k_t = {:.8g} N/m, c_t = {:.8g} N s/m, m_t = {:.8g} kg'.format(*fit.track))


def _write_plot(fit: MountFit, args: argparse.Namespace) -> None:
    """Write the data-against-fit figure to ``--plot``."""
    from mount_analysis.output.mount_plots import dynamic_stiffness_figure
    from mount_analysis.output.plots import save_figure

    data = fit.data
    frequency = np.geomspace(data.frequency_hz.min(), data.frequency_hz.max(), 400)
    figure = dynamic_stiffness_figure(frequency, fit.model(2 * np.pi * frequency),
                                      f'{args.data}: data and fit', data.stiffness,
                                      data.frequency_hz)
    try:
        save_figure(figure, args.plot)
    except OSError as error:
        raise CliError(f'--plot {args.plot}: cannot write: {error.strerror or error}') from None


def run(args: argparse.Namespace) -> int:
    """Fit a mount's branches to measured dynamic stiffness and loss angle."""
    if not 0 <= args.maxwell <= MAX_BRANCHES:
        raise CliError(f'--maxwell: must be 0 to {MAX_BRANCHES} (the node\'s limit of branches '
                       f'per mount), got {args.maxwell}')
    MOUNT_NAMES_SPEC.named('--mount').check([args.mount])
    if args.maxwell == 0 and not args.track:
        raise CliError('--maxwell 0 without --track: nothing to fit beyond k_a and c_a')
    try:
        data = read_mount_csv(args.data)
    except MountDataError as error:
        raise CliError(str(error)) from None
    try:
        fit = fit_mount(data, args.maxwell, args.track)
    except ValueError as error:  # data the optimiser cannot start from
        raise CliError(f'{args.data}: cannot be fitted: {error}') from None
    if args.out:
        params, header = _parameters(fit, args)
        try:
            with open(args.out, 'w', encoding='utf-8') as stream:
                stream.write(parameters_to_yaml(params, NODE_NAME, header))
        except OSError as error:
            raise CliError(f'--out {args.out}: cannot write: {error.strerror}') from None
    if args.plot:
        _write_plot(fit, args)
    if args.json:
        print_json(fit_document(fit))
        return EXIT_OK
    _print_fit(fit)
    for option, path in (('parameters', args.out), ('plot', args.plot)):
        if path:
            print(f'{option} written to {path}')
    return EXIT_OK
