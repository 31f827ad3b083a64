"""
One reading of a parameters file: the CLI's reader types every value as rcl does.

A corpus of tricky files (and every shipped config) is read by rcl, through a node started with
``--params-file`` (test/rcl_parameters.py, in a subprocess), and by
:func:`mount_analysis.parameter_files.load_parameters_file`; every value, its type and every
refusal must agree.  Three forms are read differently on purpose, each checked on its own below:
``[]`` and ``{}`` (rcl gives an unset parameter, which a node cannot declare; the reader gives an
empty array and no parameter), a mapping inside an array (rcl flattens it into arrays; the reader
refuses it), and a file without a section for the node (rcl starts the node without parameters;
the reader has no engine to read and refuses it).
"""

import json
import math
from pathlib import Path
import subprocess
import sys

import pytest

from mount_analysis.parameter_files import load_parameters_file
from mount_analysis.params import configuration_from_parameters, ParameterError

pytest.importorskip('rclpy', reason='comparing with rcl needs rclpy (the ROS wheels)')

REPO_ROOT = Path(__file__).resolve().parents[1]
RCL_READER = Path(__file__).with_name('rcl_parameters.py')

# One parameter line each, under mount_analysis: ros__parameters:
VALUES = [
    'a: 5.05e1', 'a: 6.0e1', 'a: 60e0', 'a: 1e5', 'a: 2.0e5', 'a: 1.0e+5', 'a: .5', 'a: 5.',
    'a: 0.', 'a: +5', 'a: -0', 'a: 0x1A', 'a: 010', 'a: 007', 'a: 08', 'a: 0x1p3', 'a: 1:30',
    'a: 1_000', 'a: -1_0', 'a: 0o17', 'a: 0b101', 'a: 0x', 'a: 2001-12-14',
    'a: y', 'a: Y', 'a: N', 'a: yes', 'a: Yes', 'a: yEs', 'a: on', 'a: Off', 'a: TRUE',
    'a: tRuE', 'a: false',
    "a: '50'", 'a: "1e5"', "a: 'yes'", 'a: " 5"', 'a: !!str 5', 'a: !!float 5', 'a: !!int "5"',
    'a: null', 'a: ~', "a: ''", 'a:', 'a: !!str', 'a: -',
    'a: .inf', 'a: -.Inf', 'a: .NaN', 'a: +.nan', 'a: nan', 'a: inf', 'a: 1e999', 'a: 1e-400',
    'a: 1e308', 'a: 2.2250738585072014e-308', 'a: 99999999999999999999',
    'a: 0xFFFFFFFFFFFFFFFF', 'a: -9223372036854775808', 'a: 9223372036854775808',
    'a: [1, 2.0]', 'a: [1, .5]', 'a: [1, 2]', 'a: [1e5, 2.0]', 'a: [0x10, 010]', 'a: [yes, no]',
    'a: [yes, a]', "a: ['a', b]", 'a: [a, 1]', 'a: [~, x]', 'a: [1, ]', 'a: [[1], [2]]',
    'b: {<<: {c: 1}, d: 2}', 'a: &x 1\n    b: *x', 'a: &x 1', '1: 5', 'true: 5', 'a.b: {c: 1}',
    'a: |\n      5', 'a: >-\n      5', 'a: 5 # comment', 'a: "\\u00e9"',
    'a: [1, 2]\n    a: x',
]
# Whole files.
FILES = [
    '/**:\n  ros__parameters: {a: 1, b: 2}\nmount_analysis:\n  ros__parameters: {a: 3}\n',
    'mount_analysis:\n  ros__parameters: {a: 3}\n/**:\n  ros__parameters: {a: 1, b: 2}\n',
    '---\nmount_analysis:\n  ros__parameters: {a: 1}\n---\nmount_analysis:\n'
    '  ros__parameters: {b: 1}\n',
    '---\nmount_analysis:\n  ros__parameters: {a: 1}\n---\n',
    'mount_analysis:\n  ros__parameters:\n    a.b: 1\n    a: {c: 2}\n',
    'foo: 5\n',
    'mount_analysis:\n  ros__parameters:\n    a: [1, 2\n',
    # The report's file: doubles written as 1e5 and 5.05e1 make the same model for both.
    'mount_analysis:\n  ros__parameters:\n'
    '    body: {mass: 5.05e1, inertia: [1.65e0, 2.43, 2.54, 0.0, 0.0, 0.0]}\n'
    '    mount_names: [m1, m2, m3]\n'
    '    mounts:\n'
    '      m1: {position: [0.3, -0.2, -0.1], stiffness: [1e5, 2.0e5, 1.0e5]}\n'
    '      m2: {position: [0.3, 0.2, -0.1], stiffness: [1e5, 2.0e5, 1.0e5]}\n'
    '      m3: {position: [-0.3, 0.0, -0.1], stiffness: [2e5, 4.0e5, 2e5]}\n',
]


def corpus(directory: Path) -> list[Path]:
    """Write the corpus and return its files, the shipped configs after them."""
    paths = []
    texts = [f'mount_analysis:\n  ros__parameters:\n    {line}\n' for line in VALUES] + FILES
    for index, text in enumerate(texts):
        path = directory / f'case_{index:03d}.yaml'
        path.write_text(text, encoding='utf-8')
        paths.append(path)
    return paths + sorted((REPO_ROOT / 'config').glob('*.yaml'))


def rcl_readings(paths: list[Path]) -> dict[str, dict]:
    """Return what rcl makes of each file (one subprocess for all)."""
    proc = subprocess.run([sys.executable, str(RCL_READER), *map(str, paths)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def typed(value):
    """Return a value as ``[rcl type name, value]``, non-finite doubles as their repr."""
    if isinstance(value, list):
        element = typed(value[0])[0] if value else 'NOT_SET'
        return [f'{element}_ARRAY', [typed(item)[1] for item in value]]
    kind = {bool: 'BOOL', int: 'INTEGER', float: 'DOUBLE', str: 'STRING'}[type(value)]
    if isinstance(value, float) and not math.isfinite(value):
        value = repr(value)
    return [kind, value]


def cli_reading(path: Path) -> dict:
    """Return what the CLI's reader makes of a file, in rcl_readings' form."""
    try:
        return {'values': {name: typed(value)
                           for name, value in load_parameters_file(path).items()}}
    except ParameterError as error:
        assert '\n' not in str(error) and str(path) in str(error)
        return {'refused': str(error)}


@pytest.fixture(scope='module')
def readings(tmp_path_factory):
    """Return (path, rcl's reading, the CLI's reading) for every corpus file."""
    paths = corpus(tmp_path_factory.mktemp('corpus'))
    rcl = rcl_readings(paths)
    return [(path, rcl[str(path)], cli_reading(path)) for path in paths]


@pytest.mark.ros
def test_rcl_and_the_cli_read_every_file_alike(readings):
    """Every value and type agree, and a file is refused by both or by neither."""
    differences = []
    for path, rcl, cli in readings:
        if ('refused' in rcl) != ('refused' in cli) or rcl.get('values') != cli.get('values'):
            differences.append(f'{path.name} {path.read_text()!r}: rcl {rcl}, cli {cli}')
    assert not differences, '\n'.join(differences)
    refused = sum('refused' in cli for _, _, cli in readings)
    assert 10 <= refused < len(readings)  # the corpus exercises both outcomes


@pytest.mark.ros
def test_the_reports_file_builds_the_same_model_as_the_node_reads(readings):
    """Doubles in exponent form are doubles: the file makes a model (it was refused)."""
    path, rcl, _ = readings[len(VALUES) + len(FILES) - 1]
    config = configuration_from_parameters(load_parameters_file(path))
    assert config.system.body.mass == rcl['values']['body.mass'][1] == 50.5
    assert rcl['values']['mounts.m1.stiffness'] == ['DOUBLE_ARRAY', [1e5, 2e5, 1e5]]


@pytest.mark.parametrize('line, words', [
    ('a: [{b: 1}]', 'a mapping inside an array'),
    ('a: [[1], [2]]', 'an array inside an array'),
    ('a: [1, 2.0]', 'mixed types'),
    ('a:', 'no value at line 3'),
])
def test_refusals_are_one_line_naming_file_and_reason(tmp_path, line, words):
    """What the reader refuses it refuses with one line that says why."""
    path = tmp_path / 'bad.yaml'
    path.write_text(f'mount_analysis:\n  ros__parameters:\n    {line}\n')
    with pytest.raises(ParameterError, match=words) as caught:
        load_parameters_file(path)
    assert '\n' not in str(caught.value)


def test_empty_collections_and_other_nodes_files(tmp_path):
    """[] is an empty array, {} no parameter, a file for another node has nothing for it."""
    path = tmp_path / 'p.yaml'
    path.write_text('mount_analysis:\n  ros__parameters:\n    a: []\n    b: {}\n    c: 1\n')
    assert load_parameters_file(path) == {'a': [], 'c': 1}
    path.write_text('other:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(ParameterError, match='no "ros__parameters" for node'):
        load_parameters_file(path)
