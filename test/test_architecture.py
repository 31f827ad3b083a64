"""
The architecture's rules, checked on the sources (static: the AST of every module).

- Only ``mount_analysis/ros/`` imports rclpy or a ROS message or interface package
  (``*_msgs``, ``*_srvs``, ``*_interfaces``, ``rosidl*``), anywhere in a module, function-local
  imports included; outside ``ros/`` a ``mount_analysis.ros`` module may only be imported
  inside a function (the one option that needs ROS, e.g. ``replay --publish``).
- The layers keep their order: core < logs < design < studies < output < ros < cli (the
  core being the modules at the top of the package). A module imports only from its own
  layer or lower ones, function-local and ``TYPE_CHECKING`` imports included.
- No import cycle between files, function-local imports included.
- The MCAP writer depends on no analysis code (model, analyses, parameters, documents).
- docs/architecture.md names every module of the tree, and no module that is not in it.
- Only mcap's public names are imported (a module's ``__all__`` where it has one).
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path
import re

from module_tree import module_files, package_modules, REPO_ROOT

ROS_PACKAGE = re.compile(r'^(rclpy|rcl_interfaces|rosidl\w*|\w+_msgs|\w+_srvs|\w+_interfaces)$')
WRITER = 'mount_analysis.logs.writer'
ANALYSIS_MODULES = re.compile(
    r'^mount_analysis\.(model|modal|tra|response|simulation|params|analysis|documents'
    r'|torque_signals|design|studies|output|cli|ros)(\.|$)')
# The layers from the bottom up; a module imports only from its own layer or a lower one.
LAYERS = ('core', 'logs', 'design', 'studies', 'output', 'ros', 'cli')
# Imports against the layer order the code needs, with the reason: none today.
LAYER_EXCEPTIONS: dict[tuple[str, str], str] = {}
ARCHITECTURE_DOC = REPO_ROOT / 'docs' / 'architecture.md'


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


def layer_of(name: str) -> str:
    """Return the layer of a module: its folder under the package, or ``core``."""
    parts = name.split('.')
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else 'core'


def dependencies(modules: dict[str, Path]) -> dict[str, dict[str, int]]:
    """Return, for each module, the package modules it imports and the line of the first."""
    graph: dict[str, dict[str, int]] = {}
    for name, path in modules.items():
        package = name if path.name == '__init__.py' else name.rpartition('.')[0]
        graph[name] = {}
        for module, line, _ in imports(path, package):
            if module in modules and module != name:
                graph[name].setdefault(module, line)
    return graph


def layer_violations(modules: dict[str, Path]) -> list[str]:
    """Return the imports from a higher layer, as readable lines (exceptions left out)."""
    problems = []
    for name, imported in dependencies(modules).items():
        for module, line in imported.items():
            if (LAYERS.index(layer_of(module)) > LAYERS.index(layer_of(name))
                    and (name, module) not in LAYER_EXCEPTIONS):
                problems.append(f'{name}:{line} ({layer_of(name)}) imports {module} '
                                f'({layer_of(module)})')
    return problems


def import_cycles(modules: dict[str, Path]) -> list[list[str]]:
    """Return each set of modules that import one another in a ring, sorted (Tarjan's SCCs)."""
    graph = dependencies(modules)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(name: str) -> None:
        index[name] = low[name] = len(index)
        stack.append(name)
        for module in graph[name]:
            if module not in index:
                visit(module)
                low[name] = min(low[name], low[module])
            elif module in stack:
                low[name] = min(low[name], index[module])
        if low[name] == index[name]:
            ring = stack[stack.index(name):]
            del stack[stack.index(name):]
            if len(ring) > 1:
                cycles.append(sorted(ring))

    for name in graph:
        if name not in index:
            visit(name)
    return sorted(cycles)


def cycle_lines(modules: dict[str, Path]) -> list[str]:
    """Return each import cycle as the imports that close it, ``a:line -> b``."""
    graph = dependencies(modules)
    return ['; '.join(f'{a}:{graph[a][b]} -> {b}' for a in ring for b in ring if b in graph[a])
            for ring in import_cycles(modules)]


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


def test_each_layer_imports_only_its_own_or_lower_layers() -> None:
    """Layers: core < logs < design < studies < output < ros < cli, function-local imports in."""
    problems = layer_violations(package_modules())
    assert not problems, '\n'.join(problems)


def test_no_import_cycle_between_files() -> None:
    """No module reaches itself through the imports of others, function-local ones included."""
    cycles = cycle_lines(package_modules())
    assert not cycles, 'import cycles:\n' + '\n'.join(cycles)


def test_the_layer_and_cycle_checks_see_hidden_imports(tmp_path: Path) -> None:
    """A function-local import upwards and a ring through TYPE_CHECKING imports are caught."""
    sources = {
        'model': 'from typing import TYPE_CHECKING\n'
                 'from mount_analysis import arrays\n'
                 'if TYPE_CHECKING:\n'
                 '    from mount_analysis.output import tables\n',
        'arrays': 'def build():\n'
                  '    from mount_analysis.model import Mount\n',
        'output/tables': 'import numpy\n',
    }
    modules = {}
    for name, source in sources.items():
        path = tmp_path / f'{name}.py'
        path.parent.mkdir(exist_ok=True)
        path.write_text(source, encoding='utf-8')
        modules['mount_analysis.' + name.replace('/', '.')] = path
    assert layer_violations(modules) == [
        'mount_analysis.model:4 (core) imports mount_analysis.output.tables (output)']
    assert cycle_lines(modules) == [
        'mount_analysis.arrays:2 -> mount_analysis.model; '
        'mount_analysis.model:2 -> mount_analysis.arrays']


def documented_modules() -> set[str]:
    """Return the modules docs/architecture.md's ``## Modules`` section names (``dir/x.py``)."""
    text = ARCHITECTURE_DOC.read_text(encoding='utf-8')
    section = text.split('\n## Modules\n', 1)[1].split('\n## ', 1)[0]
    return set(re.findall(r'`((?:\w+/)?\w+\.py)`', section))


def test_the_architecture_document_names_every_module() -> None:
    """Each module on disk is named in docs/architecture.md's module list, and nothing else."""
    named = documented_modules()
    assert sorted(module_files() - named) == [], 'modules on disk the document does not name'
    assert sorted(named - module_files()) == [], 'modules the document names that do not exist'


def private_mcap_imports(modules: dict[str, Path]) -> list[str]:
    """Return each ``from mcap.X import Y`` whose Y is not public (not in X's ``__all__``)."""
    problems = []
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(encoding='utf-8'), str(path))):
            if isinstance(node, ast.ImportFrom) and (node.module or '').startswith('mcap.'):
                module = importlib.import_module(node.module)
                public = getattr(module, '__all__', None)
                for alias in node.names:
                    if alias.name.startswith('_') or (public is not None
                                                      and alias.name not in public):
                        problems.append(f'{name}:{node.lineno} imports {node.module}.'
                                        f'{alias.name}')
    return problems


def test_only_public_mcap_names_are_imported(tmp_path: Path) -> None:
    """The reader and writer use mcap's public API; the check sees a non-public name."""
    assert private_mcap_imports(package_modules()) == []
    probe = tmp_path / 'probe.py'
    probe.write_text('from mcap.stream_reader import breakup_chunk, StreamReader\n',
                     encoding='utf-8')
    assert private_mcap_imports({'mount_analysis.probe': probe}) == [
        'mount_analysis.probe:1 imports mcap.stream_reader.breakup_chunk']
