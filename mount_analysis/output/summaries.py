"""
Readable summaries of the documents: design synthesis, model updating, tolerance studies, logs.

Each function takes a versioned JSON document (``mount_analysis/decouple/1``, ``identify/1``,
``robustness/1``, ``replay/1`` and the replay check and FRF results) and returns the text the
command line prints; the tables are those of :mod:`mount_analysis.output.tables`.
"""

from __future__ import annotations

from typing import Any

from mount_analysis.output.tables import number, Table


# -- design synthesis and model updating ---------------------------------------------------


def _variables_table(document: dict[str, Any], extra: bool = False) -> Table:
    headers = ['variable', 'unit', 'low', 'high', 'old', 'new']
    rows = []
    for v in document['variables']:
        row = [v['name'], v['unit'], number(v['low'], 5), number(v['high'], 5),
               number(v['old'], 6), number(v['new'], 6)]
        if extra:
            notes = (['at bound'] if v['at_bound'] else []) + (
                ['poorly determined'] if v['poorly_determined'] else [])
            change = v['change_percent']
            row += ['-' if change is None else f'{change:+.2f}', ', '.join(notes)]
        rows.append(row)
    if extra:
        headers += ['change %', 'note']
    return Table.build(headers, rows, [False, False, True, True, True, True]
                       + ([True, False] if extra else []))


def _ties_text(document: dict[str, Any]) -> list[str]:
    return [f'tied: {t["name"]} = {"-" if t["sign"] < 0 else ""}{t["source"]} '
            f'({number(t["old"], 6)} -> {number(t["new"], 6)})' for t in document['ties']]


def decouple_text(document: dict[str, Any]) -> str:
    """Return the readable summary of a ``mount_analysis/decouple/1`` document."""
    before, after = document['before'], document['after'] or {}
    after_tra = after.get('tra', {})
    rows = [
        ['stiffness residual', number(before['tra']['stiffness_residual'], 3),
         number(after_tra.get('stiffness_residual'), 3)],
    ]
    if 'damping' in document['conditions']:
        rows.append(['damping residual', number(before['tra']['damping_residual'], 3),
                     number(after_tra.get('damping_residual'), 3)])
    rows += [
        ['FRF coupling ratio', number(before['frf_coupling_ratio'], 3),
         number(after.get('frf_coupling_ratio'), 3)],
        ['natural frequencies (Hz)',
         ' '.join(number(f, 4) for f in before['natural_frequencies_hz']),
         ' '.join(number(f, 4) for f in after.get('natural_frequencies_hz', []))],
        ['decoupled', 'yes' if before['tra']['decoupled'] else 'no',
         'yes' if after_tra.get('decoupled') else 'no'],
    ]
    comparison = Table.build(['', 'before', 'after'], rows, [False, True, True])
    lines = [
        f'decouple {document["source"] or ""}: {document["message"]}',
        '',
        _variables_table(document).text(),
        *_ties_text(document),
        '',
        comparison.text(),
        '',
        f'{document["evaluations"]} designs evaluated in {document["batched_calls"]} batched '
        f'calls, {document["time_s"]:.3f} s ({document["method"]})',
    ]
    return '\n'.join(lines)


def identify_text(document: dict[str, Any]) -> str:
    """Return the readable summary of a ``mount_analysis/identify/1`` document."""
    before, after = document['before'], document['after']
    measured = document['measured']
    with_zeta = any(z is not None for z in measured['damping_ratio'])
    headers = ['measured', 'Hz', 'mode', 'before Hz', 'error %', 'after Hz', 'error %']
    if with_zeta:
        headers += ['zeta', 'before', 'after']
    rows = []
    for k, pair in enumerate(document['pairing']['pairs']):
        row = [str(k + 1), number(measured['frequency_hz'][k], 4), str(pair['mode'] + 1),
               number(before['paired_frequency_hz'][k], 4),
               _signed(before['frequency_error_percent'][k]),
               number(after['paired_frequency_hz'][k], 4),
               _signed(after['frequency_error_percent'][k])]
        if with_zeta:
            row += [number(measured['damping_ratio'][k], 3),
                    number(before['paired_damping_ratio'][k], 3),
                    number(after['paired_damping_ratio'][k], 3)]
        rows.append(row)
    modes = Table.build(headers, rows)
    pairing = document['pairing']
    lines = [
        f'identify {document["source"] or ""} ({document["frequencies"]} frequencies): '
        f'{document["message"]}',
        '',
        modes.text(),
        f'pairing by {pairing["method"]}' + (', refitted once after the pairing changed'
                                             if pairing['refits'] else ''),
        '',
        _variables_table(document, extra=True).text(),
        *_ties_text(document),
        '',
        f'{document["evaluations"]} designs evaluated in {document["batched_calls"]} batched '
        f'calls, {document["time_s"]:.3f} s',
    ]
    return '\n'.join(lines)


def _signed(value: float | None) -> str:
    return '-' if value is None else f'{value:+.2f}'


# -- tolerance studies ---------------------------------------------------------------------


def _cell(stats: dict[str, float] | None, key: str, digits: int) -> str:
    return '-' if stats is None else f'{stats[key]:.{digits}f}'


def robustness_text(document: dict[str, Any]) -> str:
    """
    Return the plain-text summary of a ``mount_analysis/robustness/1`` document.

    Parameters
    ----------
    document : dict
        The study's document.

    Returns
    -------
    str

    """
    if document['method'] == 'corners':
        how = f'{document["designs"]} corners'
    else:
        how = (f'{document["designs"]} Monte Carlo samples ({document["distribution"]}, '
               f'seed {document["seed"]})')
    names = ', '.join(f['name'] for f in document['factors'][:6])
    more = len(document['factors']) - 6
    lines = [f'Tolerance study: {how} over {len(document["factors"])} factors ({names}'
             + (f', ... {more} more)' if more > 0 else ')'),
             f'valid designs: {document["valid"]}, failed: {document["failed"]}', '']
    rows = []
    for mode in document['modes']:
        f, purity = mode['frequency_hz'], mode['ked_purity_percent']
        kept = mode['dominant_dof_kept_fraction']
        rows.append([str(mode['mode']), mode['nominal_dominant_dof'] or '-',
                     f'{mode["nominal_frequency_hz"]:.2f}']
                    + [_cell(f, key, 2) for key in ('min', 'p5', 'mean', 'p95', 'max', 'std')]
                    + [_cell(purity, 'min', 1), _cell(purity, 'mean', 1),
                       '-' if kept is None else f'{100.0 * kept:.1f}'])
    headers = ['mode', 'dominant', 'nominal Hz', 'min', 'p5', 'mean', 'p95', 'max', 'std',
               'KED min %', 'KED mean %', 'same dof %']
    lines.append('Natural frequencies (Hz) and KED purity (largest KED entry) per mode:')
    lines.append(Table.build(headers, rows, [True, False] + [True] * 10).text('  '))
    tra = document['tra']
    rows = []
    for key, label in (('stiffness_residual', 'stiffness residual (30a)'),
                       ('damping_residual', 'damping residual (30b)'),
                       ('static_coupling_ratio', 'static coupling ratio'),
                       ('tra_mode_alignment', 'TRA mode alignment'),
                       ('tra_etra_angle_deg', 'TRA-eTRA angle (deg)')):
        stats = tra.get(key)
        rows.append([label] + ['-' if stats is None else f'{stats[k]:.4g}'
                               for k in ('min', 'p5', 'mean', 'p95', 'max')])
    lines += ['', f'TRA decoupling (tolerance {document["tra_tolerance"]:g}; nominal '
              f'{"decoupled" if tra["nominal_decoupled"] else "coupled"}: stiffness '
              f'residual {tra["nominal_stiffness_residual"]:.3g}, damping residual '
              f'{tra["nominal_damping_residual"]:.3g}):',
              Table.build(['', 'min', 'p5', 'mean', 'p95', 'max'], rows).text('  '),
              f'decoupled: {tra["decoupled_count"]} of {document["designs"]} designs '
              f'({100.0 * tra["decoupled_fraction"]:.2f} %; failed designs count as coupled)']
    return '\n'.join(lines)


# -- recorded logs -------------------------------------------------------------------------


def _seconds(document: dict[str, Any], time_ns: int) -> str:
    start = document['start_ns']
    return f'{(time_ns - start) * 1e-9:+.3f} s' if start is not None else f'{time_ns} ns'


def replay_summary_text(document: dict[str, Any]) -> str:
    """Return a log's summary document (:func:`mount_analysis.logs.summary.summary`) as text."""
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


def replay_check_text(result: dict[str, Any]) -> str:
    """Return a log's re-simulation check (:func:`mount_analysis.logs.check.check`) as text."""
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


def replay_frf_text(document: dict[str, Any], plot: str) -> str:
    """Return the FRF estimate of a log (its ``document()``) and where its plot went as text."""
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
