"""
The design-review report: one Markdown page and one self-contained HTML page with figures.

The report is built once as a list of blocks (headings, paragraphs, lists, tables, images) and
rendered twice, so ``report.md`` and ``report.html`` always say the same thing.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass
import datetime
import html
from pathlib import Path
from typing import Any, Sequence, Union

import numpy as np

from mount_analysis import __version__
from mount_analysis.analysis import analyse, Analysis
from mount_analysis.damping_models import damping_condition_checked, lookup_damping_model
from mount_analysis.documents import amplitude_frf_document, impulse_document
from mount_analysis.documents import modes_document, tra_document
from mount_analysis.load_documents import static_document
from mount_analysis.params import Configuration
from mount_analysis.output.force_plots import local_force_figure
from mount_analysis.output.load_tables import displacement_text, load_case_table
from mount_analysis.output.plots import ked_figure, save_figure, time_figure, TimeSeries
from mount_analysis.output.animation import mode_file, mode_stills
from mount_analysis.output.plots import DEFAULT_FLOOR, frf_figure, FrfSeries
from mount_analysis.output import tables
from mount_analysis.output.tables import Table

FRF_FILE = 'frf.png'
IMPULSE_FILE = 'impulse.png'
KED_FILE = 'ked.png'
MOUNT_FORCES_FILE = 'mount_forces.png'
MARKDOWN_FILE = 'report.md'
HTML_FILE = 'report.html'
STYLE = ('body{font-family:sans-serif;max-width:70em;margin:2em auto;padding:0 1em;'
         'color:#222}table{border-collapse:collapse;margin:0.5em 0 1em}'
         'th,td{border:1px solid #bbb;padding:0.2em 0.6em}th{background:#eee}'
         'td.num{text-align:right;font-family:monospace}img{max-width:100%}'
         '.status{font-size:1.2em;font-weight:bold}')


@dataclass(frozen=True)
class Heading:
    """A section heading."""

    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text; ``strong`` marks a status line."""

    text: str
    strong: bool = False


@dataclass(frozen=True)
class Bullets:
    """A bulleted list of plain-text items."""

    items: tuple[str, ...]


@dataclass(frozen=True)
class Image:
    """A PNG figure next to the report."""

    file: str
    alt: str


Block = Union[Heading, Paragraph, Bullets, Table, Image]


@dataclass(frozen=True)
class ReportFiles:
    """Where the report went."""

    directory: Path
    markdown: Path
    html: Path
    figures: tuple[Path, ...]


def _model_blocks(config: Configuration) -> list[Block]:
    system = config.system
    inertia = system.body.components()
    damping = lookup_damping_model(system.damping_model).describe(system.rayleigh)
    return [
        Heading(2, 'Model'),
        Bullets((
            f'mass: {system.body.mass:g} kg',
            'inertia about the CG (kg m^2): Ixx = {:g}, Iyy = {:g}, Izz = {:g}, '
            'Ixy = {:g}, Ixz = {:g}, Iyz = {:g} (tensor entries, J[0,1] = Ixy)'.format(*inertia),
            f'torque axis (body frame): {tables.vector(system.torque_axis, 4)}',
            f'damping model: {damping}',
            f'{len(system.mounts)} mounts: {", ".join(system.mount_names)}',
        )),
        tables.mounts_table(config),
    ]


def _static_blocks(static: dict[str, Any] | None) -> list[Block]:
    if static is None:
        return [Heading(2, 'Static load cases'),
                Paragraph('None: K is singular (rigid-body modes), there is no static '
                          'equilibrium.')]
    blocks: list[Block] = [
        Heading(2, 'Static load cases'),
        Paragraph(f'Weight {static["weight_n"]:.5g} N. Each mount\'s deflection d and force F '
                  'on the chassis along its own p, q, r axes (r: compression), and its share '
                  'of the weight (its force along gravity over the weight).')]
    for case in static['load_cases']:
        blocks += [Paragraph(f'{case["name"]}: CG {displacement_text(case["displacement"])}; '
                             f'the mounts balance the load to '
                             f'{case["equilibrium_residual"]:.2g}.'),
                   load_case_table(case)]
    return blocks


def _amplitude_note(frf: dict[str, Any]) -> str:
    """Return the sentence saying the FRF is at a torque amplitude (none when linear)."""
    amplitude = frf.get('amplitude')
    if amplitude is None:
        return ''
    return (f' At a torque amplitude of {amplitude["torque_nm"]:g} N m '
            '(analysis.torque_amplitude_nm): the describing-function response per N m, and '
            'the mount forces below with it.')


def report_documents(analysis: Analysis, frequency_hz: np.ndarray, duration: float = 1.0,
                     dt: float = 1e-3) -> dict[str, dict[str, Any] | None]:
    """
    Return the documents a report is written from: modes, tra, frf, impulse and static.

    The FRF is at ``analysis.torque_amplitude_nm`` (the linear one at 0); ``static`` is None
    when K is singular.
    """
    config = analysis.config
    docs: dict[str, dict[str, Any] | None] = {
        'modes': modes_document(analysis), 'tra': tra_document(analysis),
        'frf': amplitude_frf_document(config, frequency_hz,
                                      config.settings.torque_amplitude_nm),
        'impulse': impulse_document(config, duration, dt)}
    try:
        docs['static'] = static_document(config)
    except ValueError:  # K singular: no static equilibrium (said in the report)
        docs['static'] = None
    return docs


def report_blocks(name: str, source: str, config: Configuration,
                  docs: dict[str, dict[str, Any] | None]) -> list[Block]:
    """Return the report's blocks from :func:`report_documents` (``name``: the design)."""
    modes, tra, frf, impulse = docs['modes'], docs['tra'], docs['frf'], docs['impulse']
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    damping_note = '' if damping_condition_checked(tra['damping_model']) else \
        ' (not needed: proportional)'
    warnings = tuple(modes['warnings'])
    if not modes['stable']:
        warnings += ('the damped system has a pole with a positive real part (unstable)',)
    return [
        Heading(1, f'Mounting-system design review: {name}'),
        Paragraph(f'Parameters file: {source}. Generated {stamp} by mount_analysis '
                  f'{__version__}. Units SI unless stated; q = [x, y, z, theta_x, theta_y, '
                  'theta_z] about the centre of gravity, body frame.'),
        Paragraph(f'TRA status: {tables.tra_verdict(tra)} (stiffness residual '
                  f'{tra["stiffness_residual"]:.3g}, damping residual '
                  f'{tra["damping_residual"]:.3g}{damping_note}, tolerance '
                  f'{tra["tolerance"]:g})', strong=True),
        *_model_blocks(config),
        Heading(2, 'Undamped modes'),
        tables.undamped_modes_table(modes, ked=False),
        Heading(2, 'Mode shapes'),
        Paragraph('Each undamped mode at its largest displacement (magnified): the box is the '
                  'uniform box with the powertrain\'s mass and principal moments, blue bars the '
                  'mounts along their compression axes, the dashed line the TRA (green when '
                  'decoupled, orange when not).'),
        *[Image(mode_file(r + 1), f'Mode {r + 1}, {mode["frequency_hz"]:.3g} Hz')
          for r, mode in enumerate(modes['undamped'])],
        Heading(2, 'Kinetic-energy distribution'),
        Paragraph('Share of each mode\'s kinetic energy in each dof (%), with the full mass '
                  'matrix (products of inertia included).'),
        tables.ked_table(modes),
        Image(KED_FILE, 'Kinetic-energy distribution per mode'),
        Heading(2, 'Damped (complex) modes'),
        tables.damped_modes_table(modes),
        Paragraph('Mode shapes as the paper\'s Table 3 prints them: |entry| in mm (x, y, z) '
                  'and deg (theta), divided by the largest, of the complex modes.'),
        tables.table3_table(modes, 'damped'),
        Paragraph(f'Non-proportionality index sigma, Eq. (31): '
                  f'{modes["nonproportionality_index"]:.4g} (SI); normalised '
                  f'{modes["nonproportionality_index_normalised"]:.4g} (0: proportional, '
                  'at most 1).'),
        Heading(2, 'Torque roll axis decoupling'),
        tables.tra_table(tra),
        *_static_blocks(docs['static']),
        Heading(2, 'Frequency response to a unit crank torque'),
        Paragraph('Magnitude of the response per dof; dotted vertical lines: undamped '
                  'natural frequencies.' + _amplitude_note(frf)),
        Image(FRF_FILE, 'Frequency-response functions'),
        tables.frf_peaks_table(frf),
        Paragraph('Peak force each mount transmits to the chassis (body axes):'),
        tables.mount_force_table(frf),
        Paragraph('Force of each mount along its own p, q, r axes, dB re 1 N per N m:'),
        Image(MOUNT_FORCES_FILE, 'Mount forces along their own axes'),
        Heading(2, 'Response to a 1 N m s torque impulse'),
        Paragraph(f'Free response after the impulse, {impulse["t"][-1]:g} s in steps of '
                  f'{impulse["t"][1] - impulse["t"][0]:g} s (exact at the steps).'),
        Image(IMPULSE_FILE, 'Impulse response'),
        tables.impulse_peaks_table(impulse),
        Heading(2, 'Warnings'),
        Bullets(warnings) if warnings else Paragraph('None.'),
    ]


def render_markdown(blocks: Sequence[Block]) -> str:
    """Render report blocks as Markdown (images referenced by file name)."""
    parts = []
    for block in blocks:
        if isinstance(block, Heading):
            parts.append('#' * block.level + ' ' + block.text)
        elif isinstance(block, Paragraph):
            parts.append(f'**{block.text}**' if block.strong else block.text)
        elif isinstance(block, Bullets):
            parts.append('\n'.join(f'- {item}' for item in block.items))
        elif isinstance(block, Table):
            parts.append(block.markdown())
        else:
            parts.append(f'![{block.alt}]({block.file})')
    return '\n\n'.join(parts) + '\n'


def render_html(blocks: Sequence[Block], directory: Path) -> str:
    """Render report blocks as one self-contained HTML page (images embedded as data URIs)."""
    parts = []
    for block in blocks:
        if isinstance(block, Heading):
            parts.append(f'<h{block.level}>{html.escape(block.text)}</h{block.level}>')
        elif isinstance(block, Paragraph):
            css = ' class="status"' if block.strong else ''
            parts.append(f'<p{css}>{html.escape(block.text)}</p>')
        elif isinstance(block, Bullets):
            items = ''.join(f'<li>{html.escape(item)}</li>' for item in block.items)
            parts.append(f'<ul>{items}</ul>')
        elif isinstance(block, Table):
            parts.append(block.html())
        else:
            data = base64.b64encode((directory / block.file).read_bytes()).decode('ascii')
            parts.append(f'<p><img src="data:image/png;base64,{data}" '
                         f'alt="{html.escape(block.alt)}" title="{html.escape(block.file)}"></p>')
    title = next((b.text for b in blocks if isinstance(b, Heading)), 'mount_analysis report')
    return ('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>\n'
            + '\n'.join(parts) + '\n</body></html>\n')


def write_report(config: Configuration, source: str, directory: str | Path,
                 frequency_hz: np.ndarray, duration: float = 1.0,
                 dt: float = 1e-3, floor: float = DEFAULT_FLOOR) -> ReportFiles:
    """
    Analyse a configuration and write the report and its figures into ``directory``.

    Parameters
    ----------
    config : Configuration
        The validated model.
    source : str
        Where the parameters came from (shown in the report; its stem names the design).
    directory : str or Path
        Output directory, created if needed.
    frequency_hz : numpy.ndarray
        Frequencies of the FRF (Hz).
    duration, dt : float
        Length and step of the impulse response (s).
    floor : float
        Magnitude floor of the figures, relative to their largest response.

    Returns
    -------
    ReportFiles

    Raises
    ------
    OSError
        When the directory or a file cannot be written.
    mount_analysis.amplitude_response.HarmonicBalanceError
        When the harmonic balance at ``analysis.torque_amplitude_nm`` does not converge.

    """
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    name = Path(source).stem
    analysis = analyse(config)
    docs = report_documents(analysis, frequency_hz, duration, dt)
    figures = {
        FRF_FILE: frf_figure([FrfSeries.from_documents(name, docs['frf'], docs['modes'])],
                             f'{name}: response to a unit crank torque', floor),
        IMPULSE_FILE: time_figure([TimeSeries.from_document(name, docs['impulse'])],
                                  f'{name}: response to a 1 N m s torque impulse', floor),
        MOUNT_FORCES_FILE: local_force_figure(
            np.asarray(docs['frf']['frequency_hz']),
            {mount: entry['magnitude']
             for mount, entry in docs['frf']['mount_force_local'].items()},
            f'{name}: force of each mount along its p, q, r axes per N m of crank torque',
            'frequency (Hz)', log_x=True),
        KED_FILE: ked_figure(analysis.undamped.ked_percent[0],
                             analysis.undamped.frequency_hz[0],
                             f'{name}: kinetic-energy distribution (%)'),
    }
    figures.update(mode_stills(analysis, name))
    for file_name, figure in figures.items():
        save_figure(figure, out / file_name)
    blocks = report_blocks(name, source, config, docs)
    (out / MARKDOWN_FILE).write_text(render_markdown(blocks), encoding='utf-8')
    (out / HTML_FILE).write_text(render_html(blocks, out), encoding='utf-8')
    return ReportFiles(out, out / MARKDOWN_FILE, out / HTML_FILE,
                       tuple(out / file_name for file_name in figures))
