"""Check the package manifest and the layouts that colcon and pip install."""

import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

from catkin_pkg.package import parse_package
import mount_analysis
import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE = 'mount_analysis'
BIN_DIR = Path(sys.executable).parent

EXEC_DEPENDS = {
    'rclpy', 'geometry_msgs', 'sensor_msgs', 'std_msgs', 'std_srvs', 'diagnostic_msgs',
    'visualization_msgs',
    'python3-numpy', 'python3-scipy', 'python3-yaml', 'python3-matplotlib',
}
TEST_DEPENDS = {'ament_flake8', 'ament_pep257', 'python3-pytest'}
ROS_EXECUTABLES = {
    'node': 'mount_analysis.ros.node:main',
    'lifecycle_node': 'mount_analysis.ros.lifecycle_node:main',
    'torque_source': 'mount_analysis.ros.torque_source:main',
    'replay': 'mount_analysis.cli.replay:main',
    'demo': 'mount_analysis.ros.demo:main',
}
PIP_SCRIPTS = {
    'mount-analysis': 'mount_analysis.cli.main:main',
    'mount-analysis-node': 'mount_analysis.ros.node:main',
    'mount-analysis-lifecycle-node': 'mount_analysis.ros.lifecycle_node:main',
    'mount-analysis-torque-source': 'mount_analysis.ros.torque_source:main',
    'mount-analysis-replay': 'mount_analysis.cli.replay:main',
}
# What is not part of the sources: VCS data, environments, build and install trees, caches.
NOT_SOURCES = shutil.ignore_patterns(
    '.git', '.venv', 'build', 'install', 'log', 'out', '__pycache__', '*.egg-info',
    '.pytest_cache', '.hypothesis', '*.mcap')
COMMAND_TIMEOUT_S = 120


def run(cmd: list[str], cwd: Path) -> str:
    """
    Run a command and return its standard output; fail the test on a non-zero exit.

    Parameters
    ----------
    cmd : list[str]
        The command and its arguments.
    cwd : Path
        The working directory.

    Returns
    -------
    str
        What the command printed on standard output.

    """
    env = dict(os.environ)
    env.pop('COLCON', None)
    proc = subprocess.run(
        cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S)
    assert proc.returncode == 0, (
        f'{cmd} exited with {proc.returncode}\n{proc.stdout}\n{proc.stderr}')
    return proc.stdout


def console_scripts(entry_points_txt: str) -> dict[str, str]:
    """
    Parse the ``console_scripts`` section of an ``entry_points.txt``.

    Parameters
    ----------
    entry_points_txt : str
        The file's text.

    Returns
    -------
    dict[str, str]
        Script name to ``module:function``.

    """
    scripts = {}
    section = None
    for line in entry_points_txt.splitlines():
        line = line.strip()
        if line.startswith('['):
            section = line.strip('[]')
        elif '=' in line and section == 'console_scripts':
            name, target = (part.strip() for part in line.split('=', 1))
            scripts[name] = target
    return scripts


@pytest.fixture(scope='module')
def source_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Copy the repository's sources to a temporary directory (no build trees in the repo)."""
    dest = tmp_path_factory.mktemp('src') / PACKAGE
    shutil.copytree(REPO_ROOT, dest, ignore=NOT_SOURCES)
    return dest


@pytest.fixture(scope='module')
def colcon_prefix(source_copy: Path) -> Path:
    """Build the copy with colcon and return the package's install prefix."""
    work = source_copy.parent.parent / 'colcon'
    run([str(BIN_DIR / 'colcon'), '--log-base', str(work / 'log'), 'build',
         '--base-paths', str(source_copy),
         '--build-base', str(work / 'build'), '--install-base', str(work / 'install')],
        cwd=work.parent)
    # colcon's default isolated layout: one prefix per package.
    return work / 'install' / PACKAGE


def test_manifest_declares_an_ament_python_package() -> None:
    """package.xml is format 3 with the dependencies, build type and maintainer expected."""
    root = ET.parse(REPO_ROOT / 'package.xml').getroot()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert root.findtext('name') == PACKAGE
    assert root.findtext('version') == mount_analysis.__version__
    assert {e.text for e in root.iter('exec_depend')} >= EXEC_DEPENDS
    assert {e.text for e in root.iter('test_depend')} >= TEST_DEPENDS
    assert root.findtext('export/build_type') == 'ament_python'
    assert root.findtext('license') == 'Apache-2.0'
    emails = [m.get('email') for m in root.iter('maintainer')]
    assert emails
    for email in emails:
        assert re.fullmatch(r'[^@\s]+@[^@\s]+\.[A-Za-z]{2,}', email or ''), email


def test_manifest_passes_catkin_pkg_validation() -> None:
    """catkin_pkg, which colcon-ros uses, accepts the manifest (else it is plain Python)."""
    package = parse_package(str(REPO_ROOT / 'package.xml'))
    assert package.name == PACKAGE
    assert package.get_build_type() == 'ament_python'


def test_colcon_identifies_an_ament_python_package(source_copy: Path) -> None:
    """``colcon list`` classifies the package as ros.ament_python."""
    out = run([str(BIN_DIR / 'colcon'), '--log-base', os.devnull, 'list',
               '--base-paths', str(source_copy)], cwd=source_copy.parent)
    fields = out.split()
    assert fields[0] == PACKAGE
    assert fields[-1] == '(ros.ament_python)'


@pytest.mark.slow
def test_colcon_install_has_the_layout_ros2_run_uses(colcon_prefix: Path) -> None:
    """The ament index marker, manifest, configs and executables are where ROS looks."""
    marker = colcon_prefix / 'share/ament_index/resource_index/packages' / PACKAGE
    assert marker.is_file()
    share = colcon_prefix / 'share' / PACKAGE
    assert (share / 'package.xml').read_text() == (REPO_ROOT / 'package.xml').read_text()
    configs = sorted(p.name for p in (REPO_ROOT / 'config').glob('*.yaml'))
    assert configs, 'the repository has no config/*.yaml'
    assert sorted(p.name for p in (share / 'config').glob('*.yaml')) == configs
    for name in ('foxglove_layout.json', 'mount_analysis.rviz'):
        assert (share / 'config' / name).read_text() == (REPO_ROOT / 'config' / name).read_text()
    assert (share / 'launch' / 'mount_analysis.launch.py').is_file()
    lib = colcon_prefix / 'lib' / PACKAGE
    for name in [*ROS_EXECUTABLES, 'mount-analysis']:
        assert (lib / name).is_file(), name
        assert os.access(lib / name, os.X_OK), name
    assert not (colcon_prefix / 'bin').exists()


@pytest.mark.slow
def test_colcon_executables_resolve_to_the_entry_points(colcon_prefix: Path) -> None:
    """The installed wrappers' metadata, found first on the path, maps names to mains."""
    site = next(colcon_prefix.glob('lib/python3*/site-packages'))
    probe = (
        'import importlib.metadata as md, sys\n'
        'dist = md.distribution(sys.argv[1])\n'
        'print(dist.locate_file(""))\n'
        'for ep in dist.entry_points.select(group="console_scripts"):\n'
        '    print(ep.name, ep.value)\n')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(site)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    # Run from the prefix: `python -c` puts the working directory first on sys.path, and a
    # source tree holds the .egg-info of an editable pip install.
    proc = subprocess.run(
        [sys.executable, '-c', probe, PACKAGE], cwd=colcon_prefix, env=env,
        capture_output=True, text=True, timeout=COMMAND_TIMEOUT_S, check=True)
    location, *lines = proc.stdout.splitlines()
    assert Path(location).resolve() == site.resolve()
    scripts = dict(line.split(' ', 1) for line in lines)
    assert scripts == {**ROS_EXECUTABLES, **PIP_SCRIPTS}


@pytest.mark.slow
def test_pip_wheel_has_no_script_that_shadows_nodejs(
        source_copy: Path, tmp_path: Path) -> None:
    """A pip install gets only the mount-analysis* scripts (no ``node`` in the venv's bin/)."""
    run([sys.executable, '-m', 'pip', 'wheel', '--quiet', '--no-deps',
         '--wheel-dir', str(tmp_path), str(source_copy)], cwd=tmp_path)
    (wheel,) = tmp_path.glob('*.whl')
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
        (entry_points,) = [n for n in names if n.endswith('.dist-info/entry_points.txt')]
        scripts = console_scripts(archive.read(entry_points).decode())
    assert scripts == PIP_SCRIPTS
    data = f'{PACKAGE}-{mount_analysis.__version__}.data/data/'
    assert data + 'share/ament_index/resource_index/packages/' + PACKAGE in names
    assert data + f'share/{PACKAGE}/package.xml' in names
