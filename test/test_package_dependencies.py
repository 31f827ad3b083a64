"""package.xml declares, with its rosdep key, every module the installed code imports."""

import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ET

import yaml

REPO_ROOT = Path(__file__).resolve().parents[1]
# What `rosdep install` needs to make each imported top-level module available.  The keys are
# those of ros/rosdistro (rosdep/base.yaml, python.yaml, the ROS packages of the distribution;
# mcap-ros2-support is its pip key) or of rosdep/mount_analysis.yaml (mcap, threadpoolctl).
ROSDEP_KEYS = {
    'ament_index_python': 'ament_index_python',
    'diagnostic_msgs': 'diagnostic_msgs',
    'geometry_msgs': 'geometry_msgs',
    'launch': 'launch',
    'launch_ros': 'launch_ros',
    'matplotlib': 'python3-matplotlib',
    'mpl_toolkits': 'python3-matplotlib',  # mplot3d ships with matplotlib
    'mcap': 'python3-mcap-pip',
    'mcap_ros2': 'mcap-ros2-support',
    'numpy': 'python3-numpy',
    'rcl_interfaces': 'rcl_interfaces',
    'rclpy': 'rclpy',
    'rosidl_runtime_py': 'rosidl_runtime_py',
    'scipy': 'python3-scipy',
    'sensor_msgs': 'sensor_msgs',
    'std_msgs': 'std_msgs',
    'std_srvs': 'std_srvs',
    'threadpoolctl': 'python3-threadpoolctl',
    'tqdm': 'python3-tqdm',
    'visualization_msgs': 'visualization_msgs',
    'yaml': 'python3-yaml',
}
# Imported only by an opt-in feature (the dask-chunked tolerance study, `pip install .[dask]`).
OPTIONAL = {'dask', 'distributed'}
# Declared although nothing imports them (none at present).
DECLARED_WITHOUT_IMPORT: set[str] = set()


def installed_sources() -> list[Path]:
    """Return the Python files colcon installs: the package and the launch files."""
    return sorted((REPO_ROOT / 'mount_analysis').rglob('*.py')) + sorted(
        (REPO_ROOT / 'launch').glob('*.py'))


def imported_modules(path: Path) -> set[str]:
    """Return the top-level names of every absolute import in ``path`` (also in functions)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split('.')[0])
    return names


def third_party_imports() -> dict[str, set[str]]:
    """Return each imported module that is neither the standard library nor this package."""
    users: dict[str, set[str]] = {}
    for path in installed_sources():
        for name in imported_modules(path):
            if name in sys.stdlib_module_names or name in ('mount_analysis', '__future__'):
                continue
            users.setdefault(name, set()).add(str(path.relative_to(REPO_ROOT)))
    return users


def exec_depends() -> set[str]:
    """Return the keys of package.xml's ``exec_depend`` and ``depend`` elements."""
    root = ET.parse(REPO_ROOT / 'package.xml').getroot()
    return {e.text.strip() for tag in ('exec_depend', 'depend') for e in root.iter(tag)}


def test_the_walk_sees_the_imports_it_must() -> None:
    """The AST walk finds top-level and function-local imports (so the check can fail)."""
    users = third_party_imports()
    assert 'rclpy' in users and 'numpy' in users
    assert 'rosidl_runtime_py' in users  # imported inside a function of cli/replay.py
    assert 'launch_ros' in users         # the launch file


def test_every_imported_module_has_a_known_rosdep_key() -> None:
    """A new third-party import must be given its rosdep key here and in package.xml."""
    unknown = {name: sorted(paths) for name, paths in third_party_imports().items()
               if name not in ROSDEP_KEYS and name not in OPTIONAL}
    assert not unknown, f'imports without a rosdep key in this test: {unknown}'


def test_package_xml_declares_exactly_what_the_code_imports() -> None:
    """exec_depend == the keys of the imported modules (none missing, none stale)."""
    needed = {ROSDEP_KEYS[name] for name in third_party_imports() if name in ROSDEP_KEYS}
    declared = exec_depends()
    assert needed - declared == set(), f'missing in package.xml: {sorted(needed - declared)}'
    stale = declared - needed - DECLARED_WITHOUT_IMPORT
    assert stale == set(), f'declared but not imported: {sorted(stale)}'


def install_requires() -> set[str]:
    """Return the distribution names in setup.py's ``install_requires``."""
    tree = ast.parse((REPO_ROOT / 'setup.py').read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.keyword) and node.arg == 'install_requires':
            return {re.split(r'[<>=!~\[ ]', element.value)[0]
                    for element in node.value.elts}
    raise AssertionError('setup.py has no install_requires')


def test_every_pip_key_installs_a_requirement_of_setup_py():
    """The repository's pip keys install, on Debian and Ubuntu, what setup.py requires."""
    definitions = yaml.safe_load((REPO_ROOT / 'rosdep' / 'mount_analysis.yaml').read_text())
    pip_keys = {key for key in exec_depends() if key.endswith('-pip')}
    assert pip_keys <= set(definitions)
    for key in pip_keys:
        for platform in ('debian', 'ubuntu'):
            (package,) = definitions[key][platform]['pip']['packages']
            assert package in install_requires(), f'{key}: {package} is not in setup.py'
