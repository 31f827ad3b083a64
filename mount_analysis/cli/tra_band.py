"""
``mount-analysis tra CONFIG --over-band [--plot F.png] [--torque-amplitude T0]``: over the band.

With frequency-dependent mounts the decoupling conditions hold, if at all, in a part of the
band: at each frequency they are evaluated with K(w) = Re K*(w) and C_eq(w) = Im K*(w) / w.
Constant mounts give the same residuals at every frequency.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from mount_analysis.amplitude_band import amplitude_band, flagged_bands
from mount_analysis.amplitude_response import HarmonicBalanceError
from mount_analysis.analysis import analyse
from mount_analysis.cli.common import CliError, EXIT_COUPLED, EXIT_OK, print_json
from mount_analysis.cli.common import print_warnings
from mount_analysis.dynamic_analysis import BandResiduals
from mount_analysis.output import tables
from mount_analysis.params import Configuration


def decoupled_bands(band: BandResiduals) -> list[list[float]]:
    """Return the [first, last] frequencies (Hz) of each run of decoupled frequencies."""
    return flagged_bands(band.frequency_hz, band.decoupled)


def band_document(config: Configuration, frequency_hz: np.ndarray,
                  torque_nm: float = 0.0) -> dict[str, Any]:
    """
    Return ``mount_analysis/tra_band/1``: both residuals at every frequency.

    ``forced_coupling_ratio`` is the forced response's coupling at each frequency and
    ``forced_decoupled_bands_hz`` where it is below the tolerance; at a torque amplitude T0 > 0
    the residuals and the response are those of the harmonic balance and ``amplitude`` holds
    ``torque_nm`` and each mount's ``mount_amplitude_m`` per frequency.
    """
    analysis = analyse(config)
    tolerance = config.settings.tolerance
    at_amplitude = amplitude_band(config.system, frequency_hz, tolerance, torque_nm)
    band = at_amplitude.residuals
    internal = analysis.internal_modes or ()
    forced = at_amplitude.forced_coupling
    extra: dict[str, Any] = {
        'forced_coupling_ratio': forced.tolist(),
        'forced_decoupled_bands_hz': flagged_bands(band.frequency_hz, forced < tolerance)}
    if torque_nm:
        extra['amplitude'] = {'torque_nm': float(torque_nm), 'mount_amplitude_m': {
            name: at_amplitude.mount_amplitude_m[:, i].tolist()
            for i, name in enumerate(config.system.mount_names)}}
    return {
        'schema': 'mount_analysis/tra_band/1',
        'frequency_hz': band.frequency_hz.tolist(),
        'stiffness_residual': band.stiffness_residual.tolist(),
        'damping_residual': band.damping_residual.tolist(),
        'decoupled': [bool(flag) for flag in band.decoupled],
        'decoupled_bands_hz': decoupled_bands(band),
        'tolerance': float(tolerance),
        'mode_frequencies_hz': analysis.damped.natural_frequency_hz[0].tolist(),
        'internal_modes': [{'label': mode.label, 'natural_frequency_hz':
                            mode.natural_frequency_hz} for mode in internal],
        **extra,
    }


def run(args: argparse.Namespace, config: Configuration, frequency_hz: np.ndarray,
        write_plot, torque: float = 0.0) -> int:
    """Print (or plot) the residuals over the band at torque amplitude ``torque`` (N m)."""
    try:
        document = band_document(config, frequency_hz, torque)
    except HarmonicBalanceError as error:
        raise CliError(f'torque amplitude {torque:g} N m: {error}') from None
    if args.plot:
        from mount_analysis.output.mount_plots import residual_band_figure

        figure = residual_band_figure(
            np.array(document['frequency_hz']), np.array(document['stiffness_residual']),
            np.array(document['damping_residual']), document['tolerance'],
            document['mode_frequencies_hz'],
            [mode['natural_frequency_hz'] for mode in document['internal_modes']],
            args.title or f'TRA decoupling residuals over the band: {Path(args.config).stem}')
        write_plot(figure, args.plot)
    coupled = not document['decoupled_bands_hz']
    if args.json:
        print_json(document)
    else:
        print_warnings(config)
        bands = ', '.join(f'{low:.4g}-{high:.4g} Hz' for low, high in
                          document['decoupled_bands_hz']) or 'nowhere in the band'
        forced = ', '.join(f'{low:.4g}-{high:.4g} Hz' for low, high in
                           document['forced_decoupled_bands_hz']) or 'nowhere in the band'
        where = (f' at a torque amplitude of {torque:g} N m' if torque
                 else ' (linear mounts: no torque amplitude)')
        print(f'{Path(args.config).stem}{where}: decoupled (both residuals < '
              f'{document["tolerance"]:g}): {bands}; forced response coupled below '
              f'{document["tolerance"]:g}: {forced}')
        rows = [[f'{f:.4g}', f'{k:.3g}', f'{c:.3g}', 'yes' if d else 'no'] for f, k, c, d in
                zip(document['frequency_hz'], document['stiffness_residual'],
                    document['damping_residual'], document['decoupled'])]
        print(tables.Table.build(('f (Hz)', 'stiffness residual', 'damping residual',
                                  'decoupled'), rows, [True, True, True, False]).text('  '))
        if args.plot:
            print(f'plot written to {args.plot}')
    return EXIT_COUPLED if args.check and coupled else EXIT_OK
