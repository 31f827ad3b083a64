"""
The architecture's rules, checked on the sources (static: the AST of every module).

- Only ``mount_analysis/ros/`` imports rclpy or a ROS message or interface package
  (``*_msgs``, ``*_srvs``, ``*_interfaces``, ``rosidl*``), anywhere in a module, function-local
  imports included; outside ``ros/`` a ``mount_analysis.ros`` module may only be imported
  inside a function (the one option that needs ROS, e.g. ``replay --publish``).
- The MCAP writer depends on no analysis code (model, analyses, parameters, documents).
"""

from __future__ import annotations

import ast
from pathlib import Path
import re

REPO_ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIR = REPO_ROOT / 'mount_analysis'
ROS_PACKAGE = re.compile(r'^(rclpy|rcl_interfaces|rosidl\w*|\w+_msgs|\w+_srvs|\w+_interfaces)$')
WRITER = 'mount_analysis.logs.writer'
ANALYSIS_MODULES = re.compile(
    r'^mount_analysis\.(model|modal|tra|response|simulation|params|analysis|documents'
    r'|torque_signals|design|studies|output|cli|ros)(\.|$)')


def package_modules() -> dict[str, Path]:
    """Return every module of the package by dotted name."""
    modules = {}
    for path in sorted(PACKAGE_DIR.rglob('*.py')):
        parts = path.relative_to(REPO_ROOT).with_suffix('').parts
        if parts[-1] == '__init__':
            parts = parts[:-1]
        modules['.'.join(parts)] = path
    return modules


def imports(path: Path, package: str | None = None) -> list[tuple[str, int, bool]]:
    """
    Return what a module imports: (absolute module name, line, inside a function).

    ``from X import Y`` yields X and X.Y (Y may be a module); relative imports are resolved
    against ``package`` (default: the module's package in the repository).
    """
    tree = ast.parse(path.read_text(encoding='utf-8'), str(path))
    if package is None:
        package = '.'.join(path.relative_to(REPO_ROOT).with_suffix('').parts[:-1])
    found: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, local: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inside = local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef,
                                                 ast.Lambda))
            if isinstance(child, ast.Import):
                found.extend((alias.name, child.lineno, inside) for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ''
                if child.level:
                    anchor = package.split('.')[:len(package.split('.')) - child.level + 1]
                    base = '.'.join(anchor + ([base] if base else []))
                found.append((base, child.lineno, inside))
                found.extend((f'{base}.{alias.name}', child.lineno, inside)
                             for alias in child.names)
            visit(child, inside)

    visit(tree, False)
    return found


def boundary_violations(modules: dict[str, Path]) -> list[str]:
    """Return the imports outside ros/ that break the ROS boundary, as readable lines."""
    problems = []
    for name, path in modules.items():
        if name == 'mount_analysis.ros' or name.startswith('mount_analysis.ros.'):
            continue
        for module, line, local in imports(path, name.rpartition('.')[0]):
            where = f'{name}:{line}'
            if ROS_PACKAGE.match(module.split('.')[0]):
                problems.append(f'{where} imports {module}')
            elif module.startswith('mount_analysis.ros') and not local:
                problems.append(f'{where} imports {module} at module level')
    return problems


def static_closure(start: str, modules: dict[str, Path]) -> set[str]:
    """Return the package modules that ``start`` imports, directly or through others."""
    seen, todo = set(), [start]
    while todo:
        name = todo.pop()
        if name in seen or name not in modules:
            continue
        seen.add(name)
        todo.extend(module for module, _, _ in imports(modules[name]) if module in modules)
    return seen - {start}


def test_only_the_ros_folder_imports_rclpy_or_message_packages() -> None:
    """No module outside ros/ imports rclpy, a message/interface package or (eagerly) ros/."""
    problems = boundary_violations(package_modules())
    assert not problems, '\n'.join(problems)


def test_the_boundary_check_sees_function_local_and_relative_imports(tmp_path: Path) -> None:
    """The check catches an import hidden in a function, a relative ros import, a *_msgs."""
    source = ('import numpy\n'
              'from . import ros\n'
              'def draw():\n'
              '    from geometry_msgs.msg import WrenchStamped\n'
              '    import rclpy.node\n')
    path = tmp_path / 'probe.py'
    path.write_text(source, encoding='utf-8')
    problems = boundary_violations({'mount_analysis.probe': path})
    assert problems == [
        'mount_analysis.probe:2 imports mount_analysis.ros at module level',
        'mount_analysis.probe:4 imports geometry_msgs.msg',
        'mount_analysis.probe:4 imports geometry_msgs.msg.WrenchStamped',
        'mount_analysis.probe:5 imports rclpy.node']


def test_the_writer_depends_on_no_analysis_code() -> None:
    """logs/writer.py reaches, through its imports, none of the model or analysis modules."""
    modules = package_modules()
    reached = static_closure(WRITER, modules)
    assert sorted(name for name in reached if ANALYSIS_MODULES.match(name)) == []
