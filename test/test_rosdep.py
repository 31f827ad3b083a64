"""
Every rosdep key of package.xml resolves: upstream (ros/rosdistro) or the repository's file.

The upstream keys the package relies on are pinned here; where a copy of the upstream database
is available (``MOUNT_ANALYSIS_ROSDEP_UPSTREAM``, or a ``rosdep-upstream/`` folder in a directory
beside the repository, holding ros/rosdistro's ``base.yaml``, ``python.yaml``,
``jazzy_distribution.yaml`` and an ``index-v4.yaml``) the pin is checked against it and
``rosdep install --simulate`` is run offline against it.
"""

import os
from pathlib import Path
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
REPOSITORY_ROSDEP = REPO_ROOT / 'rosdep' / 'mount_analysis.yaml'
# The upstream rosdep keys package.xml uses: ROS packages of the Jazzy distribution, and keys
# of ros/rosdistro's rosdep/base.yaml and python.yaml (mcap-ros2-support is a pip key there).
UPSTREAM_ROS_PACKAGES = {
    'ament_flake8', 'ament_index_python', 'ament_pep257', 'diagnostic_msgs', 'geometry_msgs',
    'launch', 'launch_ros', 'rcl_interfaces', 'rclpy', 'rosidl_runtime_py', 'sensor_msgs',
    'std_msgs', 'std_srvs', 'visualization_msgs',
}
UPSTREAM_SYSTEM_KEYS = {
    'mcap-ros2-support': 'mcap-ros2-support',  # key: the PyPI package it installs, if pip
    'python3-matplotlib': None,
    'python3-numpy': None,
    'python3-pytest': None,
    'python3-scipy': None,
    'python3-tqdm': None,
    'python3-yaml': None,
}
DEPENDENCY_TAGS = ('depend', 'build_depend', 'exec_depend', 'test_depend', 'buildtool_depend')
SNAPSHOT_FILES = ('base.yaml', 'python.yaml', 'jazzy_distribution.yaml', 'index-v4.yaml')


def package_keys() -> set[str]:
    """Return every dependency key of package.xml."""
    root = ET.parse(REPO_ROOT / 'package.xml').getroot()
    return {e.text.strip() for tag in DEPENDENCY_TAGS for e in root.iter(tag)}


def repository_definitions() -> dict:
    """Return the keys rosdep/mount_analysis.yaml defines."""
    return yaml.safe_load(REPOSITORY_ROSDEP.read_text())


def pip_packages(definition: dict) -> set[str]:
    """Return the PyPI packages a rosdep definition installs on any platform."""
    found = set()
    for rule in definition.values():
        if isinstance(rule, dict) and 'pip' in rule:
            found.update(rule['pip']['packages'])
    return found


def upstream_snapshot() -> Path | None:
    """Return the folder of the upstream rosdep database copy, None when there is none."""
    candidates = [Path(os.environ['MOUNT_ANALYSIS_ROSDEP_UPSTREAM'])] \
        if os.environ.get('MOUNT_ANALYSIS_ROSDEP_UPSTREAM') else \
        sorted(REPO_ROOT.parent.glob('*/rosdep-upstream'))
    for folder in candidates:
        if all((folder / name).is_file() for name in SNAPSHOT_FILES):
            return folder
    return None


def test_every_key_is_upstream_or_defined_by_the_repository():
    """A key neither pinned upstream nor in rosdep/mount_analysis.yaml cannot resolve."""
    known = UPSTREAM_ROS_PACKAGES | set(UPSTREAM_SYSTEM_KEYS) | set(repository_definitions())
    unresolved = package_keys() - known
    assert not unresolved, f'no rosdep definition for {sorted(unresolved)}'


def test_the_repository_defines_only_what_upstream_lacks():
    """No key of the repository's file is, or installs what, an upstream key provides."""
    definitions = repository_definitions()
    upstream_pip = {package for package in UPSTREAM_SYSTEM_KEYS.values() if package}
    for key, definition in definitions.items():
        assert key not in UPSTREAM_SYSTEM_KEYS and key not in UPSTREAM_ROS_PACKAGES, key
        duplicated = pip_packages(definition) & upstream_pip
        assert not duplicated, f'{key} re-defines upstream keys for {sorted(duplicated)}'
    assert set(definitions) <= package_keys(), 'the repository defines keys nobody uses'


def test_the_readme_names_the_rosdep_source_line():
    """The one-line instruction that registers the repository's file is documented."""
    line = 'rosdep/mount_analysis.yaml" \\'
    docs = (REPO_ROOT / 'docs' / 'colcon_and_rosdep.md').read_text()
    assert line in docs and line in (REPO_ROOT / 'README.md').read_text()


@pytest.fixture(scope='module')
def snapshot() -> Path:
    """Return the upstream database copy, or skip saying where it is looked for."""
    folder = upstream_snapshot()
    if folder is None:
        pytest.skip('no copy of the upstream rosdep database: set MOUNT_ANALYSIS_ROSDEP_UPSTREAM '
                    'or put a rosdep-upstream/ folder beside the repository')
    return folder


def test_the_pinned_upstream_keys_exist_upstream(snapshot):
    """The pin matches the database: each key exists, and the pip one installs its package."""
    keys = {}
    for name in ('base.yaml', 'python.yaml'):
        keys.update(yaml.safe_load((snapshot / name).read_text()))
    missing = {key for key in UPSTREAM_SYSTEM_KEYS if key not in keys}
    assert not missing, f'not upstream: {sorted(missing)}'
    for key, package in UPSTREAM_SYSTEM_KEYS.items():
        if package:
            assert pip_packages(keys[key]) == {package}
    distribution = yaml.safe_load((snapshot / 'jazzy_distribution.yaml').read_text())
    released = {package for repository in distribution['repositories'].values()
                for package in repository.get('release', {}).get('packages', [])}
    released |= {name for name, repository in distribution['repositories'].items()
                 if 'release' in repository and 'packages' not in repository['release']}
    assert UPSTREAM_ROS_PACKAGES - released == set()
    for key in repository_definitions():
        assert key not in keys and key not in released, f'{key} is upstream now'


def rosdep_environment(snapshot: Path, scratch: Path) -> dict[str, str]:
    """Return the environment that points rosdep at the snapshot and the repository's file."""
    sources = scratch / 'sources.list.d'
    sources.mkdir()
    (sources / '20-default.list').write_text(
        f'yaml file://{snapshot / "base.yaml"}\nyaml file://{snapshot / "python.yaml"}\n'
        f'yaml file://{REPOSITORY_ROSDEP}\n')
    index = yaml.safe_load((snapshot / 'index-v4.yaml').read_text())
    index['distributions']['jazzy']['distribution'] = [
        f'file://{snapshot / "jazzy_distribution.yaml"}']
    (scratch / 'index-v4.yaml').write_text(yaml.safe_dump(index))
    return {**os.environ, 'ROSDEP_SOURCE_PATH': str(sources),
            'ROSDISTRO_INDEX_URL': f'file://{scratch / "index-v4.yaml"}',
            'ROS_HOME': str(scratch / 'ros_home'), 'ROS_DISTRO': 'jazzy'}


@pytest.mark.slow
def test_rosdep_install_simulate_resolves_every_key(snapshot, tmp_path):
    """`rosdep install --from-paths src --ignore-src --simulate` succeeds, offline."""
    rosdep = shutil.which('rosdep', path=str(Path(sys.executable).parent)) or \
        shutil.which('rosdep')
    if rosdep is None:
        pytest.skip('rosdep is not installed (pip install rosdep)')
    environment = rosdep_environment(snapshot, tmp_path)
    (tmp_path / 'ws' / 'src').mkdir(parents=True)
    (tmp_path / 'ws' / 'src' / 'mount_analysis').symlink_to(REPO_ROOT)
    update = subprocess.run([rosdep, 'update', '--rosdistro', 'jazzy'], env=environment,
                            capture_output=True, text=True, timeout=120)
    assert update.returncode == 0, update.stdout + update.stderr
    install = subprocess.run(
        [rosdep, 'install', '--from-paths', 'src', '--ignore-src', '--simulate',
         '--rosdistro', 'jazzy', '--os=ubuntu:noble', '-y'],
        cwd=tmp_path / 'ws', env=environment, capture_output=True, text=True, timeout=120)
    output = install.stdout + install.stderr
    assert install.returncode == 0, output
    assert 'Cannot locate rosdep definition' not in output
    for installed in ('mcap-ros2-support', 'mcap', 'python3-threadpoolctl', 'ros-jazzy-rclpy'):
        assert installed in output, output
