"""The package layout (issue 12): the public face, light imports, no import cycles.

The import graph is read from the source (``ast``), counting function-local (lazy) imports
and ignoring ``if TYPE_CHECKING:`` blocks (never executed). A module importing a module that
imports it, even lazily, is a cycle: dispatch must sit above what it dispatches.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import coverage_opt

PACKAGE = Path(coverage_opt.__file__).resolve().parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(path: Path, known: set[str]) -> set[str]:
    """Modules of the package imported by ``path`` at run time (lazy imports included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name in known)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in known else node.module)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {m for m in found if m in known}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph[v]:
                out.append(sorted(comp))

    sys.setrecursionlimit(10_000)
    for v in sorted(graph):
        if v not in index:
            strong(v)
    return out


def test_no_import_cycles_even_lazy() -> None:
    mods = _modules()
    graph = {m: _imports(p, set(mods)) - {m} for m, p in mods.items()}
    assert _cycles(graph) == []


def test_the_cycle_check_sees_a_lazy_cycle(tmp_path: Path) -> None:
    graph = {"a": {"b"}, "b": {"a"}, "c": {"a"}}
    assert _cycles(graph) == [["a", "b"]]
    src = tmp_path / "m.py"
    src.write_text(
        "from typing import TYPE_CHECKING\n"
        "def f():\n    from coverage_opt.cover import region\n"
        "if TYPE_CHECKING:\n    from coverage_opt.sim import legs\n"
    )
    assert _imports(src, {"coverage_opt.cover.region", "coverage_opt.sim.legs"}) == {
        "coverage_opt.cover.region"
    }


def test_stage_folders_exist_with_a_docstring() -> None:
    for stage in ("cover", "patrol", "motion", "trajectory", "sim", "experiments", "bench",
                  "commands", "scenario", "plotting"):
        init = PACKAGE / stage / "__init__.py"
        assert init.is_file(), stage
        assert ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))), stage


def test_public_names_resolve_and_are_the_stage_objects() -> None:
    from coverage_opt.cover.modes import cover_region
    from coverage_opt.sim.simulation import simulate
    from coverage_opt.trajectory.problem import build_problem

    assert set(coverage_opt.__all__) == {"__version__", *coverage_opt._PUBLIC}
    for name in coverage_opt.__all__:
        assert getattr(coverage_opt, name) is not None, name
    assert coverage_opt.cover_region is cover_region
    assert coverage_opt.simulate is simulate
    assert coverage_opt.build_problem is build_problem
    assert "plan_patrol" in dir(coverage_opt)


def test_unknown_attribute_is_an_attribute_error() -> None:
    try:
        coverage_opt.no_such_name  # noqa: B018
    except AttributeError as exc:
        assert "no_such_name" in str(exc)
    else:  # pragma: no cover - the assertion below reports it
        raise AssertionError("no AttributeError")


def test_import_is_light() -> None:
    code = (
        "import sys, coverage_opt, coverage_opt.cover, coverage_opt.sim, coverage_opt.trajectory;"
        "print(sorted(m for m in ('casadi', 'cvxpy', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    bare = (
        "import sys, coverage_opt;"
        "print(sorted(m for m in ('scipy', 'shapely') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", bare], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
