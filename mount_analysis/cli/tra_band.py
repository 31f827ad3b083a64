"""
``mount-analysis tra CONFIG --over-band [--plot F.png]``: TRA residuals against frequency.

With frequency-dependent mounts the decoupling conditions hold, if at all, in a part of the
band: at each frequency they are evaluated with K(w) = Re K*(w) and C_eq(w) = Im K*(w) / w.
Constant mounts give the same residuals at every frequency.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from mount_analysis.analysis import analyse
from mount_analysis.cli.common import EXIT_COUPLED, EXIT_OK, print_json, print_warnings
from mount_analysis.dynamic_analysis import BandResiduals, residuals_over_band
from mount_analysis.output import tables
from mount_analysis.params import Configuration


def decoupled_bands(band: BandResiduals) -> list[list[float]]:
    """Return the [first, last] frequencies (Hz) of each run of decoupled frequencies."""
    runs, start = [], None
    for index, flag in enumerate(band.decoupled):
        if flag and start is None:
            start = index
        if start is not None and (not flag or index == band.decoupled.size - 1):
            end = index if flag else index - 1
            runs.append([float(band.frequency_hz[start]), float(band.frequency_hz[end])])
            start = None
    return runs


def band_document(config: Configuration, frequency_hz: np.ndarray) -> dict[str, Any]:
    """Return ``mount_analysis/tra_band/1``: both residuals at every frequency."""
    analysis = analyse(config)
    tolerance = config.settings.tolerance
    band = residuals_over_band(config.system.design(), frequency_hz, tolerance)
    internal = analysis.internal_modes or ()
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
    }


def run(args: argparse.Namespace, config: Configuration, frequency_hz: np.ndarray,
        write_plot) -> int:
    """Print (or plot) the residuals over the band; ``write_plot(figure, path)`` saves."""
    document = band_document(config, frequency_hz)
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
        print(f'{Path(args.config).stem}: decoupled (both residuals < '
              f'{document["tolerance"]:g}): {bands}')
        rows = [[f'{f:.4g}', f'{k:.3g}', f'{c:.3g}', 'yes' if d else 'no'] for f, k, c, d in
                zip(document['frequency_hz'], document['stiffness_residual'],
                    document['damping_residual'], document['decoupled'])]
        print(tables.Table.build(('f (Hz)', 'stiffness residual', 'damping residual',
                                  'decoupled'), rows, [True, True, True, False]).text('  '))
        if args.plot:
            print(f'plot written to {args.plot}')
    return EXIT_COUPLED if args.check and coupled else EXIT_OK
