"""
``mount-analysis fit-mount DATA.csv --maxwell N [--track] [--out PARAMS.yaml]``.

Reads a mount's measured dynamic stiffness (columns ``frequency_hz, stiffness_n_per_m,
loss_angle_deg``), fits k_a, c_a, N Maxwell branches and optionally an inertia track with
every parameter >= 0 (passive), prints the error at every point, and writes the mount's
parameters: with ``--config`` the whole parameters file with the mount replaced, else the
mount's branch parameters (k_a and c_a as a comment, to set in its stiffness and damping).

Data at several compression amplitudes (the column ``amplitude_m`` after ``frequency_hz``)
are fitted with the amplitude models as well, ``payne`` (unless ``--no-payne``) and
``decoupler_gap_m`` (with ``--track``, unless ``--no-decoupler``), and the error is also
reported per amplitude.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

from mount_analysis.cli.common import CliError, EXIT_OK, print_json, PROG
from mount_analysis.design.amplitude_fit import check_amplitude_fit, fit_amplitude_mount
from mount_analysis.design.amplitude_fit import DECOUPLER_MIN_AMPLITUDES
from mount_analysis.design.mount_fit import AMPLITUDE_COLUMNS, COLUMNS, fit_mount
from mount_analysis.design.mount_fit import MountData, MountDataError, MountFit, read_mount_csv
from mount_analysis.output import tables
from mount_analysis.parameter_table import MAX_BRANCHES, MOUNT_NAMES_SPEC
from mount_analysis.params import load_configuration, mount_parameter_name, NODE_NAME
from mount_analysis.params import parameters_from_configuration, parameters_to_yaml

HELP = 'fit Maxwell branches and an inertia track to a mount\'s dynamic stiffness'


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the fit-mount arguments."""
    parser.add_argument('data', metavar='DATA.csv',
                        help=f'measured dynamic stiffness, columns {", ".join(COLUMNS)}, or '
                             f'{", ".join(AMPLITUDE_COLUMNS)} at several compression '
                             'amplitudes X (m): then the amplitude models are fitted too')
    parser.add_argument('--maxwell', type=int, required=True, metavar='N',
                        help='number of Maxwell branches (spring in series with a damper), '
                             f'0 to {MAX_BRANCHES} (the node\'s limit per mount)')
    parser.add_argument('--track', action='store_true',
                        help='add an inertia track [k_t, c_t, m_t] (hydraulic mount)')
    parser.add_argument('--no-payne', action='store_true',
                        help='data at several amplitudes: fit no Payne softening of k_a')
    parser.add_argument('--no-decoupler', action='store_true',
                        help='data at several amplitudes: fit no decoupler half-gap (the '
                             'track is then linear)')
    parser.add_argument('--mount', default='m1', metavar='NAME',
                        help='the mount the parameters are written for (default m1), a name '
                             'mount_names accepts')
    parser.add_argument('--config', metavar='CONFIG.yaml',
                        help='write the whole of CONFIG with the fitted mount replaced')
    parser.add_argument('--out', metavar='PARAMS.yaml', help='write the parameters file')
    parser.add_argument('--plot', metavar='FILE.png', help='plot data against the fit (PNG)')
    parser.add_argument('--json', action='store_true', help='print the fit as JSON')
    parser.add_argument('--quiet', action='store_true',
                        help='no progress bar (a fit at several amplitudes shows one on a '
                             'terminal)')


def fit_document(fit: MountFit) -> dict[str, Any]:
    """Return ``mount_analysis/mount_fit/1``: the parameters and the error per point."""
    magnitude, angle = fit.point_errors()
    document = {
        'schema': 'mount_analysis/mount_fit/1',
        'stiffness': fit.stiffness, 'damping': fit.damping,
        'maxwell_stiffness': fit.maxwell_stiffness.tolist(),
        'maxwell_damping': fit.maxwell_damping.tolist(), 'track': fit.track.tolist(),
        'rms_relative_error': fit.rms_error,
        'frequency_hz': fit.data.frequency_hz.tolist(),
        'magnitude_error_percent': magnitude.tolist(), 'loss_angle_error_deg': angle.tolist(),
    }
    amplitude = fit.data.amplitude_m
    if amplitude is not None:
        document.update({
            'decoupler_gap_m': fit.decoupler_gap_m, 'payne': fit.payne.tolist(),
            'amplitude_m': amplitude.tolist(),
            'amplitudes': [{'amplitude_m': float(x), 'points': int(np.sum(amplitude == x)),
                            'rms_relative_error': float(e)}
                           for x, e in zip(fit.data.amplitudes, fit.amplitude_errors())]})
    return document


def _amplitude_parameters(fit: MountFit) -> dict[str, Any]:
    """Return the amplitude models of a fit as mount fields (none fitted: no field)."""
    fields: dict[str, Any] = {}
    if fit.decoupler_gap_m > 0.0:
        fields['decoupler_gap_m'] = float(fit.decoupler_gap_m)
    if fit.payne.size:
        fields['payne'] = fit.payne.tolist()
    return fields


def _parameters(fit: MountFit, args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """Return the flat parameters to write and their header comment."""
    branches = {'maxwell_stiffness': fit.maxwell_stiffness.tolist(),
                'maxwell_damping': fit.maxwell_damping.tolist(), 'track': fit.track.tolist()}
    amplitude_models = _amplitude_parameters(fit) if fit.data.amplitude_m is not None else {}
    branches.update(amplitude_models)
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
    if fit.data.amplitude_m is not None:  # the fitted models replace the mount's
        for key in ('decoupler_gap_m', 'payne'):
            params.pop(mount_parameter_name(args.mount, key), None)
    for key, value in branches.items():
        params[mount_parameter_name(args.mount, key)] = value
    for key, value in (('stiffness', fit.stiffness), ('damping', fit.damping)):
        rates = list(params[mount_parameter_name(args.mount, key)])
        rates[0] = value
        params[mount_parameter_name(args.mount, key)] = rates
    return params, header


def _print_fit(fit: MountFit) -> None:
    """Print the error at every point (and per amplitude) and the parameters."""
    magnitude, angle = fit.point_errors()
    model = fit.data_model()
    rows = [[f'{f:.4g}', f'{abs(d):.5g}', f'{abs(m):.5g}', f'{e:+.3g}',
             f'{np.degrees(np.angle(d)):.3f}', f'{np.degrees(np.angle(m)):.3f}', f'{a:+.3g}']
            for f, d, m, e, a in zip(fit.data.frequency_hz, fit.data.stiffness, model,
                                     magnitude, angle)]
    heading = ('f (Hz)', '|K*| data', '|K*| fit', 'error %', 'loss data', 'loss fit',
               'error deg')
    amplitudes = fit.data.amplitude_m
    if amplitudes is not None:
        rows = [[f'{1e3 * x:.4g}'] + row for x, row in zip(amplitudes, rows)]
        heading = ('X (mm)',) + heading
    print(tables.Table.build(heading, rows).text('  '))
    if amplitudes is not None:
        per_amplitude = [[f'{1e3 * x:.4g}', str(int(np.sum(amplitudes == x))), f'{100 * e:.4g}']
                         for x, e in zip(fit.data.amplitudes, fit.amplitude_errors())]
        print(tables.Table.build(('X (mm)', 'points', 'rms error %'), per_amplitude)
              .text('  '))
    print(f'rms relative error: {100 * fit.rms_error:.4g} %')
    print(f'k_a = {fit.stiffness:.8g} N/m, c_a = {fit.damping:.8g} N s/m')
    for j, (k, c) in enumerate(zip(fit.maxwell_stiffness, fit.maxwell_damping)):
        print(f'Maxwell {j}: k = {k:.8g} N/m, c = {c:.8g} N s/m')
    if fit.track.size:
        print('track: k_t = {:.8g} N/m, c_t = {:.8g} N s/m, m_t = {:.8g} kg'.format(*fit.track))
    if amplitudes is not None:
        print(f'decoupler_gap_m = {fit.decoupler_gap_m:.8g} m' if fit.decoupler_gap_m
              else 'decoupler: none')
        print('payne: ratio_inf = {:.8g}, x_c = {:.8g} m, exponent = {:.8g}'.format(*fit.payne)
              if fit.payne.size else 'payne: none')


def _write_plot(fit: MountFit, args: argparse.Namespace) -> None:
    """Write the data-against-fit figure to ``--plot`` (one curve per amplitude)."""
    from mount_analysis.output.mount_plots import amplitude_stiffness_figure
    from mount_analysis.output.mount_plots import dynamic_stiffness_figure
    from mount_analysis.output.plots import save_figure

    data = fit.data
    frequency = np.geomspace(data.frequency_hz.min(), data.frequency_hz.max(), 400)
    if data.amplitude_m is None:
        figure = dynamic_stiffness_figure(frequency, fit.model(2 * np.pi * frequency),
                                          f'{args.data}: data and fit', data.stiffness,
                                          data.frequency_hz)
    else:
        curves = [(x, fit.model(2 * np.pi * frequency, x), data.at_amplitude(x))
                  for x in data.amplitudes]
        figure = amplitude_stiffness_figure(
            frequency, [(x, model) for x, model, _ in curves],
            [(rows.frequency_hz, rows.stiffness) for _, _, rows in curves],
            f'{args.data}: data and fit at each amplitude')
    try:
        save_figure(figure, args.plot)
    except OSError as error:
        raise CliError(f'--plot {args.plot}: cannot write: {error.strerror or error}') from None


def _fit(data: MountData, args: argparse.Namespace) -> MountFit:
    """Fit the frequency model, with the amplitude models when the data have amplitudes."""
    if data.amplitude_m is None:
        return fit_mount(data, args.maxwell, args.track)
    payne, decoupler = not args.no_payne, args.track and not args.no_decoupler
    try:
        check_amplitude_fit(data, args.track, payne, decoupler)
    except ValueError as error:
        hint = ' (--no-payne fits without it)' if payne else ''
        raise CliError(f'{args.data}: {error}{hint}') from None
    bar = None
    if not args.quiet:
        from tqdm import tqdm

        bar = tqdm(total=1, desc='fit-mount', unit='start', file=sys.stderr, disable=None)

    def report(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        fit = fit_amplitude_mount(data, args.maxwell, args.track, payne, decoupler,
                                  report if bar is not None else None)
    finally:
        if bar is not None:
            bar.close()
    above = int(np.sum(data.amplitudes > fit.decoupler_gap_m))
    if decoupler and above < DECOUPLER_MIN_AMPLITUDES:
        print(f'{PROG}: warning: {args.data}: {above} amplitude(s) above the fitted decoupler '
              f'half-gap {fit.decoupler_gap_m:.4g} m: the gap and the track\'s scale are not '
              f'both determined (measure at least {DECOUPLER_MIN_AMPLITUDES} amplitudes above '
              'the gap)', file=sys.stderr)
    return fit


def run(args: argparse.Namespace) -> int:
    """Fit a mount's branches to measured dynamic stiffness and loss angle."""
    if not 0 <= args.maxwell <= MAX_BRANCHES:
        raise CliError(f'--maxwell: must be 0 to {MAX_BRANCHES} (the node\'s limit of branches '
                       f'per mount), got {args.maxwell}')
    MOUNT_NAMES_SPEC.named('--mount').check([args.mount])
    try:
        data = read_mount_csv(args.data)
    except MountDataError as error:
        raise CliError(str(error)) from None
    payne = data.amplitude_m is not None and not args.no_payne
    if args.maxwell == 0 and not args.track and not payne:
        raise CliError('--maxwell 0 without --track: nothing to fit beyond k_a and c_a')
    try:
        fit = _fit(data, args)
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
