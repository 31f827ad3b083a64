"""
Tables of the analysis results, rendered as plain text, Markdown or HTML.

The builders take the versioned JSON documents of :mod:`mount_analysis.documents` (or a
:class:`~mount_analysis.params.Configuration`), so the command line, the report and the JSON
output always show the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass
import html
from typing import Any, Sequence

import numpy as np

from mount_analysis.damping_models import damping_condition_checked
from mount_analysis.model import DOF_NAMES
from mount_analysis.params import Configuration


@dataclass(frozen=True)
class Table:
    """
    A table of preformatted cells.

    Attributes
    ----------
    headers : tuple of str
        Column headings.
    rows : tuple of tuple of str
        The cells, one tuple per row, as long as ``headers``.
    numeric : tuple of bool
        Per column, whether it holds numbers (right-aligned).

    """

    headers: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    numeric: tuple[bool, ...]

    @classmethod
    def build(cls, headers: Sequence[str], rows: Sequence[Sequence[str]],
              numeric: Sequence[bool] | None = None) -> 'Table':
        """Return a table; ``numeric`` defaults to all columns but the first."""
        if numeric is None:
            numeric = [False] + [True] * (len(headers) - 1)
        return cls(tuple(headers), tuple(tuple(row) for row in rows), tuple(numeric))

    def text(self, indent: str = '') -> str:
        """Return the table as aligned plain text."""
        widths = [max([len(h)] + [len(row[i]) for row in self.rows])
                  for i, h in enumerate(self.headers)]

        def line(cells: Sequence[str]) -> str:
            parts = [cell.rjust(w) if num else cell.ljust(w)
                     for cell, w, num in zip(cells, widths, self.numeric)]
            return (indent + '  '.join(parts)).rstrip()

        rule = indent + '  '.join('-' * w for w in widths)
        return '\n'.join([line(self.headers), rule] + [line(row) for row in self.rows])

    def markdown(self) -> str:
        """Return the table in GitHub-flavoured Markdown."""
        def line(cells: Sequence[str]) -> str:
            return '| ' + ' | '.join(cell.replace('|', '\\|') for cell in cells) + ' |'

        rule = '|' + '|'.join('---:' if num else ':---' for num in self.numeric) + '|'
        return '\n'.join([line(self.headers), rule] + [line(row) for row in self.rows])

    def html(self) -> str:
        """Return the table as an HTML ``<table>`` element."""
        def cells(tag: str, values: Sequence[str]) -> str:
            return ''.join(
                f'<{tag} class="{"num" if num else "txt"}">{html.escape(value)}</{tag}>'
                for value, num in zip(values, self.numeric))

        body = ''.join(f'<tr>{cells("td", row)}</tr>' for row in self.rows)
        return f'<table><thead><tr>{cells("th", self.headers)}</tr></thead>' \
               f'<tbody>{body}</tbody></table>'


def number(value: float, digits: int = 4) -> str:
    """Format a number with ``digits`` significant digits (``-`` for NaN)."""
    if value is None or not np.isfinite(value):
        return '-'
    return f'{value:.{digits}g}'


def fixed(value: float, decimals: int = 1) -> str:
    """Format a number with a fixed number of decimals (no ``-0.0``)."""
    text = f'{value:.{decimals}f}'
    return text[1:] if text.startswith('-') and float(text) == 0.0 else text


def vector(values: Sequence[float], digits: int = 4, scale: float = 1.0) -> str:
    """Format a short vector as ``[a, b, c]``."""
    return '[' + ', '.join(number(scale * v, digits) for v in values) + ']'


def matrix_table(matrix: Sequence[Sequence[float]]) -> Table:
    """Return a 6x6 matrix with the degrees of freedom as row and column labels."""
    rows = [[DOF_NAMES[i]] + [f'{v:.5g}' for v in row] for i, row in enumerate(matrix)]
    return Table.build([''] + list(DOF_NAMES), rows)


def undamped_modes_table(modes: dict[str, Any], ked: bool = True) -> Table:
    """Return mode, frequency, dominant dof, KED % per dof (optional), TRA alignment."""
    dofs = DOF_NAMES if ked else ()
    rows = [[str(r + 1), fixed(mode['frequency_hz'], 2), mode['dominant_dof']]
            + [fixed(value, 1) for value in mode['ked_percent'][:len(dofs)]]
            + [fixed(mode['tra_alignment'], 4)]
            for r, mode in enumerate(modes['undamped'])]
    headers = ['mode', 'f (Hz)', 'dominant'] + [f'KED {dof} %' for dof in dofs] \
        + ['TRA align']
    return Table.build(headers, rows, [True, True, False] + [True] * (len(dofs) + 1))


def damped_modes_table(modes: dict[str, Any]) -> Table:
    """Return natural and damped frequency, damping ratio, complexity, TRA alignment."""
    rows = [[str(r + 1), fixed(mode['natural_frequency_hz'], 2),
             fixed(mode['damped_frequency_hz'], 2), fixed(100.0 * mode['damping_ratio'], 2),
             fixed(mode['complexity'], 4), fixed(mode['tra_alignment'], 4)]
            for r, mode in enumerate(modes['damped'])]
    headers = ['mode', 'f_n (Hz)', 'f_d (Hz)', 'zeta %', 'complexity', 'TRA align']
    return Table.build(headers, rows, [True] * 6)


def internal_modes_table(modes: dict[str, Any]) -> Table:
    """Return the internal modes of frequency-dependent mounts (label, f_n, zeta, body share)."""
    rows = [[mode['label'], number(mode['natural_frequency_hz']),
             fixed(100.0 * mode['damping_ratio'], 2),
             fixed(100.0 * mode['body_energy_fraction'], 1)]
            for mode in modes['internal_modes']]
    return Table.build(('branch', 'f_n (Hz)', 'zeta %', 'body energy %'), rows)


# Table 3 of the paper: eigenvector entries in mm (x, y, z) and degrees (theta_x, y, z).
TABLE3_SCALE = np.array([1e3, 1e3, 1e3, 180.0 / np.pi, 180.0 / np.pi, 180.0 / np.pi])


def table3_entries(shape: Sequence[complex]) -> np.ndarray:
    """
    Return a mode shape as the paper's Table 3 prints it.

    Parameters
    ----------
    shape : sequence of complex or float, length 6
        The mode shape in SI (m, rad), real or complex.

    Returns
    -------
    numpy.ndarray, shape (6,)
        The magnitudes in mm and degrees, divided by the largest of them (so the dominant
        entry is 1 and the others are at most 1).

    """
    magnitude = np.abs(np.asarray(shape)) * TABLE3_SCALE
    return magnitude / magnitude.max()


def table3_table(modes: dict[str, Any], kind: str = 'damped') -> Table:
    """
    Return the paper's Table 3 view of the modes: one column per mode.

    Parameters
    ----------
    modes : dict
        A ``mount_analysis/modes/1`` document.
    kind : {'damped', 'undamped'}
        The complex modes (with their damping ratios) or the real modes (with their modal
        damping ratios u^T C u / (2 w)).

    Returns
    -------
    Table
        Per mode, the eigenvector magnitudes in mm and deg normalised to the dominant entry
        (:func:`table3_entries`), then the damping ratio (%).

    """
    if kind == 'damped':
        columns = [(mode['natural_frequency_hz'], table3_entries(mode['shape_magnitude']),
                    mode['damping_ratio']) for mode in modes['damped']]
    else:
        columns = [(mode['frequency_hz'], table3_entries(mode['shape']),
                    mode.get('modal_damping_ratio')) for mode in modes['undamped']]
    units = ('mm', 'mm', 'mm', 'deg', 'deg', 'deg')
    rows = [[f'|{dof}| ({unit})'] + [fixed(values[j], 2) for _, values, _ in columns]
            for j, (dof, unit) in enumerate(zip(DOF_NAMES, units))]
    rows.append(['zeta (%)'] + ['-' if z is None else fixed(100.0 * z, 2)
                                for _, _, z in columns])
    headers = ['mode'] + [f'{r + 1} ({f:.2f} Hz)' for r, (f, _, _) in enumerate(columns)]
    return Table.build(headers, rows)


def sweep_table(sweep: dict[str, Any]) -> Table:
    """Return one row per design of a ``mount_analysis/sweep/1`` document."""
    rows = []
    for design in sweep['designs']:
        rows.append([
            design['label'],
            ' '.join(fixed(f, 2) for f in design['undamped_frequency_hz']),
            ' '.join(fixed(100.0 * z, 1) for z in design['damping_ratio']),
            number(design['stiffness_residual'], 3), number(design['damping_residual'], 3),
            number(design['frf_coupling_ratio'], 3),
            number(design['nonproportionality_index'], 4),
            fixed(design['nonproportionality_index_relative'], 3),
            'yes' if design['decoupled'] else 'no'])
    headers = ['design', 'undamped f (Hz)', 'zeta (%)', 'res. 30a', 'res. 30b', 'FRF coupl.',
               'sigma (SI)', 'sigma/max', 'decoupled']
    return Table.build(headers, rows, [False, False, False] + [True] * 5 + [False])


def ked_table(modes: dict[str, Any]) -> Table:
    """Return the kinetic-energy distribution (%), one row per dof, one column per mode."""
    undamped = modes['undamped']
    headers = ['dof'] + [f'mode {r + 1} ({mode["frequency_hz"]:.1f} Hz)'
                         for r, mode in enumerate(undamped)]
    rows = [[dof] + [fixed(mode['ked_percent'][j], 1) for mode in undamped]
            for j, dof in enumerate(DOF_NAMES)]
    return Table.build(headers, rows)


def tra_table(tra: dict[str, Any]) -> Table:
    """Return the decoupling figures of a ``mount_analysis/tra/1`` document."""
    tolerance = tra['tolerance']
    damping_counts = damping_condition_checked(tra['damping_model'])

    def verdict(residual: float, counts: bool = True) -> str:
        if not counts:
            return 'not needed (proportional)'
        return 'ok' if residual < tolerance else 'FAILS'

    rows = [
        ['stiffness residual, Eq. (30a)', number(tra['stiffness_residual'], 3),
         f'< {tolerance:g}: {verdict(tra["stiffness_residual"])}'],
        ['damping residual, Eq. (30b)', number(tra['damping_residual'], 3),
         f'< {tolerance:g}: {verdict(tra["damping_residual"], damping_counts)}'],
        ['lambda_k (1/s^2)', number(tra['lambda_k'], 5),
         f'sqrt(lambda_k)/2pi = {np.sqrt(max(tra["lambda_k"], 0.0)) / (2 * np.pi):.2f} Hz'],
        ['lambda_c (1/s)', number(tra['lambda_c'], 5), ''],
        ['TRA mode', str(tra['tra_mode_index'] + 1),
         f'alignment {tra["tra_mode_alignment"]:.5f}'],
        ['FRF coupling ratio', number(tra['frf_coupling_ratio'], 3),
         'max |Q_perp|_M / |Q_TRA|_M over {:g}-{:g} Hz'.format(*tra['band_hz'])],
        ['TRA direction', vector(tra['tra_direction'], 4), 'x, y, z, theta_x, theta_y, theta_z'],
    ]
    if 'etra_axis' in tra:
        rows += [
            ['TRA axis', vector(tra['tra_axis'], 4), 'unit rotation part of M^-1 T'],
            ['eTRA axis', vector(tra['etra_axis'], 4), 'unit rotation part of K^-1 T (static)'],
            ['TRA-eTRA angle (deg)', number(tra['tra_etra_angle_deg'], 3),
             '0 when the static twist is about the TRA'],
        ]
    if 'etra_screw' in tra:
        rows += screw_rows(tra['etra_screw'])
    return Table.build(['quantity', 'value', 'note'], rows, [False, True, False])


def screw_rows(screw: dict[str, Any]) -> list[list[str]]:
    """Return the (quantity, value, note) rows of an ``etra_screw`` entry."""
    distance, pitch = screw['distance_m'], screw['pitch_m_per_rad']
    return [
        ['eTRA screw point (mm)',
         '-' if None in screw['point'] else vector(screw['point'], 4, 1e3),
         'point of the static screw axis nearest the CG'],
        ['eTRA screw distance (mm)', '-' if distance is None else number(1e3 * distance, 4),
         'from the CG; 0 and pitch 0: a pure rotation about the CG'],
        ['eTRA screw pitch (mm/rad)', '-' if pitch is None else number(1e3 * pitch, 4),
         'slide along the axis per radian'],
    ]


def band_list(bands: list[list[float]], band_hz: list[float]) -> str:
    """Return bands as ``over 24.64-25.33 Hz, ...`` or ``nowhere in 1-80 Hz``."""
    if not bands:
        return f'nowhere in {band_hz[0]:g}-{band_hz[1]:g} Hz'
    return 'over ' + ', '.join(f'{low:.4g}-{high:.4g} Hz' for low, high in bands)


def verdict_scope_text(holds: dict[str, Any], tolerance: float) -> str:
    """Return where a verdict holds, from the ``holds`` entry of ``mount_analysis/tra/1``."""
    if holds.get('failure'):
        bands = f'bands not computed ({holds["failure"]})'
    else:
        bands = (f'residuals < {tolerance:g} '
                 f'{band_list(holds["residual_decoupled_bands_hz"], holds["band_hz"])}; '
                 f'forced coupling < {100.0 * tolerance:g} % '
                 f'{band_list(holds["forced_decoupled_bands_hz"], holds["band_hz"])}')
    where = '' if holds['evaluation_hz'] is None else f' at {holds["evaluation_hz"]:g} Hz'
    if holds.get('operating_amplitude_m'):
        return (f'{where} ({bands}), linearised at a compression amplitude of '
                f'{1e3 * holds["operating_amplitude_m"]:g} mm (simulation.operating_amplitude_m)')
    if holds['linear']:
        return f'{where} ({bands}), linear'
    return f'{where}, linear; at T0 = {holds["torque_amplitude_nm"]:g} N m: {bands}'


def tra_verdict(tra: dict[str, Any]) -> str:
    """Return ``DECOUPLED`` or ``COUPLED``, and where it holds when the document says so."""
    verdict = 'DECOUPLED' if tra['decoupled'] else 'COUPLED'
    if 'holds' not in tra:
        return verdict
    return verdict + verdict_scope_text(tra['holds'], tra['tolerance'])


def mounts_table(config: Configuration) -> Table:
    """Return each mount's position (mm), angles, rates and damper placement."""
    rows = []
    for mount in config.system.mounts:
        damper = '-'
        if mount.damper_position is not None or mount.damper_orientation_deg is not None:
            damper = f'{vector(mount.effective_damper_position, 4, 1e3)} mm, ' \
                     f'{vector(mount.effective_damper_orientation_deg, 4)} deg'
        rows.append([mount.name, vector(mount.position, 4, 1e3),
                     vector(mount.orientation_deg, 4), vector(mount.stiffness, 4, 1e-3),
                     vector(mount.damping, 4), damper])
    headers = ['mount', 'position (mm)', 'angles (deg)', 'k_a, k_b, k_c (kN/m)',
               'c_a, c_b, c_c (N s/m)', 'damper at']
    return Table.build(headers, rows, [False] * 6)


def frf_peaks_table(frf: dict[str, Any]) -> Table:
    """Return the peak magnitude per dof of a ``mount_analysis/frf/1`` document and where."""
    frequency = np.asarray(frf['frequency_hz'])
    magnitude = np.abs(np.asarray(frf['real']) + 1j * np.asarray(frf['imag']))
    rows = []
    for j, dof in enumerate(DOF_NAMES):
        peak = int(np.argmax(magnitude[:, j]))
        unit = 'm/(N m)' if j < 3 else 'rad/(N m)'
        where = fixed(frequency[peak], 2) if magnitude[peak, j] > 0.0 else '-'
        rows.append([dof, number(magnitude[peak, j], 4), unit, where])
    return Table.build(['dof', 'peak |Q|', 'unit', 'at (Hz)'], rows, [False, True, False, True])


def mount_force_table(frf: dict[str, Any]) -> Table:
    """Return each mount's peak transmitted force magnitude (N per N m) per body axis."""
    frequency = np.asarray(frf['frequency_hz'])
    rows = []
    for name, values in frf['mount_force_magnitude'].items():
        force = np.asarray(values)
        cells = [name]
        for axis in range(3):
            peak = int(np.argmax(force[:, axis]))
            cells.append(f'{force[peak, axis]:.4g} @ {frequency[peak]:.1f} Hz')
        rows.append(cells)
    return Table.build(['mount', 'F_x (N/(N m))', 'F_y (N/(N m))', 'F_z (N/(N m))'], rows)


def impulse_peaks_table(impulse: dict[str, Any]) -> Table:
    """Return the peak |q| per dof of a ``mount_analysis/impulse/1`` document and when."""
    t = np.asarray(impulse['t'])
    q = np.abs(np.asarray(impulse['q']))
    rows = []
    for j, dof in enumerate(DOF_NAMES):
        peak = int(np.argmax(q[:, j]))
        unit = 'm' if j < 3 else 'rad'
        when = fixed(1e3 * t[peak], 1) if q[peak, j] > 0.0 else '-'
        rows.append([dof, number(q[peak, j], 4), unit, when])
    return Table.build(['dof', 'peak |q|', 'unit', 'at (ms)'], rows, [False, True, False, True])
