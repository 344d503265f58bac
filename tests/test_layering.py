"""The package's layering, checked on the source: which modules may import which.

Imports are read from each module's syntax tree, so imports inside functions (the lazy ones)
count too, and nothing is executed.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE_DIRS = {"rasls": ROOT / "rasls", "rasls.transforms": ROOT / "transforms",
                "rasls.losses": ROOT / "losses"}
COMMAND_MODULES = frozenset({"rasls.structured", "rasls.evaluate", "rasls.bench", "rasls.scenes",
                             "rasls.report", "rasls.render", "rasls.train", "rasls.paired",
                             "rasls.training.compare", "rasls.training.ray_sweep"})
"""The command-line modules: the only ones that may raise the command line's ``UsageError``."""


def _module_files() -> dict[str, Path]:
    """Every module of the package (dotted name to file)."""
    files: dict[str, Path] = {}
    for package, folder in PACKAGE_DIRS.items():
        for path in folder.rglob("*.py"):
            parts = path.relative_to(folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            name = ".".join((package, *parts))
            if not name.startswith("rasls.transforms") or package == "rasls.transforms":
                files[name] = path
    return files


MODULES = _module_files()


def _runtime_nodes(tree: ast.AST) -> list[ast.AST]:
    """Every node of ``tree`` except those under ``if TYPE_CHECKING:`` (annotations only)."""
    nodes: list[ast.AST] = []
    stack = [tree]
    while stack:
        node = stack.pop()
        nodes.append(node)
        children = list(ast.iter_child_nodes(node))
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            children = node.orelse
        stack.extend(children)
    return nodes


def imported_modules(module: str) -> set[str]:
    """The absolute ``rasls`` modules (and other top-level packages) that ``module`` imports
    anywhere in its source (imports for type checking only excepted); relative imports are
    resolved."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), filename=str(path))
    is_package = path.name == "__init__.py"
    names: set[str] = set()
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[:len(base) - node.level + (1 if is_package else 0)]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            names.add(target)
            names.update(f"{target}.{alias.name}" for alias in node.names
                         if f"{target}.{alias.name}" in MODULES)
    return names


def _within(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _modules_under(package: str) -> list[str]:
    return sorted(m for m in MODULES if _within(m, (package,)))


def test_the_module_listing_sees_the_packages() -> None:
    assert "rasls.mapping.slam" in MODULES
    assert "rasls.transforms.graph" in MODULES
    assert "rasls.losses" in MODULES


def test_import_reader_finds_lazy_and_relative_imports(tmp_path: Path, monkeypatch) -> None:
    source = tmp_path / "probe.py"
    source.write_text("def f():\n    from rasls.sim.world import OfficeWorld\n"
                      "from .grid import GridGeometry\n"
                      "if TYPE_CHECKING:\n    from rasls.env import RASLSEnv\n")
    monkeypatch.setitem(MODULES, "rasls.mapping.probe", source)
    found = imported_modules("rasls.mapping.probe")
    assert {"rasls.sim.world", "rasls.mapping.grid"} <= found and "rasls.env" not in found


@pytest.mark.parametrize("module", _modules_under("rasls.mapping"))
def test_mapping_depends_only_on_the_configuration_and_itself(module: str) -> None:
    wrong = {name for name in imported_modules(module)
             if name.startswith("rasls") and not _within(name, ("rasls.config", "rasls.mapping"))}
    assert not wrong, f"{module} imports {sorted(wrong)}"


@pytest.mark.parametrize("module", sorted(set(MODULES) - COMMAND_MODULES))
def test_library_modules_do_not_raise_the_command_lines_error(module: str) -> None:
    assert "UsageError" not in MODULES[module].read_text(), \
        f"{module} uses UsageError (raise a library error; the command translates it)"


def _within_any(names: set[str], prefixes: tuple[str, ...]) -> bool:
    return any(_within(name, prefixes) for name in names)


def test_scene_modules_import_no_cycle() -> None:
    """No two modules of :mod:`rasls.scene` import each other, directly or round a loop."""
    scene = _modules_under("rasls.scene")
    graph = {m: {n for n in imported_modules(m) if n in scene and n != m and n != "rasls.scene"}
             for m in scene if m != "rasls.scene"}
    visiting: list[str] = []
    done: set[str] = set()

    def visit(node: str) -> None:
        if node in visiting:
            cycle = [*visiting[visiting.index(node):], node]
            raise AssertionError(f"import cycle: {' -> '.join(cycle)}")
        if node in done:
            return
        visiting.append(node)
        for succ in graph.get(node, ()):
            visit(succ)
        visiting.pop()
        done.add(node)

    for node in graph:
        visit(node)


@pytest.mark.parametrize("module", ["rasls.scene.resolve", "rasls.training.loop",
                                    "rasls.evaluation.runner", "rasls.bench"])
def test_finding_scenes_does_not_import_gymnasium(module: str) -> None:
    """Training, evaluation and the bench find scenes without the Gymnasium registration."""
    wrong = {n for n in imported_modules(module) if _within(n, ("gymnasium", "rasls.env.gym"))}
    assert not wrong, f"{module} imports {sorted(wrong)}"


DECOMPOSITION_IMPORTS = ("__future__", "math", "collections", "dataclasses", "numpy", "cv2",
                         "rasls.config")
"""All that the free-space decomposition may import: a few standard modules, numpy, OpenCV and
the configuration's validators."""


def test_the_free_space_decomposition_is_pure_mask_geometry() -> None:
    """No planner, environment, navigation or torch behind :mod:`rasls.baselines.decomposition`
    (the DUDE planner uses it, not the other way round)."""
    wrong = {name for name in imported_modules("rasls.baselines.decomposition")
             if not _within(name, DECOMPOSITION_IMPORTS)}
    assert not wrong, f"rasls.baselines.decomposition imports {sorted(wrong)}"


RAY_MODULES = frozenset({"rasls.ray_cluster", "rasls.training.ray_collector",
                         "rasls.evaluation.ray_backend", "rasls.training.ray_sweep"})
"""The only modules that import Ray (the optional ``ray`` extra): joining a cluster, the Ray
collector, evaluation's Ray workers and the sweep helper. The training loop, the evaluation
runner and the benchmark import them lazily, when a Ray backend is asked for; whether Ray is
installed is asked of :mod:`rasls.ray_extra` without importing it."""


def test_only_the_ray_backend_modules_import_ray() -> None:
    importers = {module for module in MODULES
                 if any(_within(name, ("ray", "torchrl.collectors.distributed"))
                        for name in imported_modules(module))}
    assert importers == RAY_MODULES
