"""The house's shape, checked: the core's flight software stands alone (it is what `make embedded`
builds for a flight controller), and the Python package has no import circle and no module longer
than MAX_LINES."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "core"
PKG = ROOT / "src" / "tiltri"
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"', re.M)
MAX_LINES = 600  #: the most lines of one module of the Python package

# Modules both checks of the package below leave out, while one is being rewritten (a file named
# here must exist): none, every module is held to them.
_PENDING: set[str] = set()


def _includes(path: Path) -> list[str]:
    return INCLUDE.findall(path.read_text())


def _flight_files() -> list[Path]:
    return sorted((CORE / "src" / "flight").glob("*.[ch]")) + sorted((CORE / "include" / "tiltri" / "flight").glob("*.h"))


def test_the_core_has_its_three_sides_and_nothing_beside_them():
    assert {p.name for p in (CORE / "src").iterdir()} == {"flight", "world", "sim"}
    assert {p.name for p in (CORE / "include" / "tiltri").iterdir() if p.is_dir()} == {"flight", "world", "sim"}
    assert len(_flight_files()) > 20


def test_no_flight_file_includes_a_world_or_loop_header():
    shared = {"tiltri/tt_config.h", "tiltri/tt_types.h", "tiltri/tt_check.h", "tiltri/tt_params.h"}
    bad = []
    for f in _flight_files():
        for inc in _includes(f):
            if not (inc in shared or inc.startswith("tiltri/flight/") or "/" not in inc):
                bad.append(f"{f.relative_to(ROOT)}: {inc}")
            if "/" not in inc and not (f.parent / inc).exists():  # a local header must sit in the same folder
                bad.append(f"{f.relative_to(ROOT)}: {inc}")
    assert not bad, "flight software includes headers outside it:\n" + "\n".join(bad)


def test_the_check_itself_catches_a_world_include(tmp_path):
    fake = tmp_path / "law.c"
    fake.write_text('#include "tiltri/flight/tt_outer.h"\n#include "tiltri/world/tt_vehicle.h"\n')
    assert _includes(fake) == ["tiltri/flight/tt_outer.h", "tiltri/world/tt_vehicle.h"]


def test_make_embedded_builds_exactly_the_flight_folder():
    text = (ROOT / "Makefile").read_text()
    assert "$(wildcard core/src/flight/*.c)" in text
    assert "core/src/flight/$$f.c" in text


# ---- the Python package -------------------------------------------------------------------------

def _modules(pkg: Path = PKG) -> dict[str, Path]:
    """Every module of a package by dotted name; a package's ``__init__.py`` under the package's name."""
    found = {}
    for path in sorted(pkg.rglob("*.py")):
        parts = path.relative_to(pkg.parent).with_suffix("").parts
        found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _imported(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The modules of the package that importing module ``name`` (at ``path``) runs: every import
    statement at any level (function-local ones and those under ``if TYPE_CHECKING`` included),
    relative or absolute. ``from P import x`` counts as an import of module ``P.x`` where that is
    a module, else of ``P``, a package meaning its ``__init__``; a package on the way that the
    importer is not inside counts too, since importing anything in it runs its ``__init__``."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            targets += [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names]
    found = set()
    for target in targets:
        while target and target not in modules:  # an attribute of a module, or a module outside the package
            target = target.rpartition(".")[0]
        if not target:
            continue
        parts = target.split(".")
        on_the_way = {".".join(parts[:k]) for k in range(1, len(parts))}
        found |= {p for p in on_the_way if p in modules and not (name + ".").startswith(p + ".")}
        if target != name:
            found.add(target)
    return found


def _import_graph(pkg: Path = PKG, pending: set[str] = frozenset()) -> dict[str, set[str]]:
    """Module -> the modules of the package it imports, the files named in ``pending`` (paths
    relative to ``pkg``) left out on both sides."""
    modules = _modules(pkg)
    left_out = {name for name, path in modules.items() if path.relative_to(pkg).as_posix() in pending}
    return {name: _imported(name, path, modules) - left_out
            for name, path in modules.items() if name not in left_out}


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle of ``graph`` as ``[a, b, ..., a]``, or None when it has none."""
    state: dict[str, int] = {}  # 1: on the current path, 2: every path from it explored
    for start in sorted(graph):
        if start in state:
            continue
        path, todo = [start], [iter(sorted(graph[start]))]
        state[start] = 1
        while todo:
            nxt = next(todo[-1], None)
            if nxt is None:
                state[path.pop()] = 2
                todo.pop()
            elif state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            elif nxt not in state:
                state[nxt] = 1
                path.append(nxt)
                todo.append(iter(sorted(graph.get(nxt, ()))))
    return None


def test_the_pending_files_exist():
    assert all((PKG / name).is_file() for name in _PENDING), "a file of _PENDING is gone: take it out of the set"


def test_the_python_package_has_no_import_circle():
    graph = _import_graph(pending=_PENDING)
    assert {"tiltri", "tiltri.studies.paper", "tiltri.campaign.runner", "tiltri.report.page"} <= set(graph)
    assert "tiltri.studies._common" in graph["tiltri.studies.paper"]  # the graph sees the package's imports
    cycle = _find_cycle(graph)
    assert cycle is None, "import circle: " + " -> ".join(cycle)


def test_no_module_of_the_python_package_is_longer_than_max_lines():
    lines = {path.relative_to(PKG).as_posix(): len(path.read_text().splitlines()) for path in _modules().values()}
    long = {name: n for name, n in lines.items() if n > MAX_LINES and name not in _PENDING}
    assert len(lines) > 20 and not long, f"modules over {MAX_LINES} lines (split them): {long}"


def test_the_cycle_finder_names_a_circle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"x": {"y"}, "y": {"y"}}) == ["y", "y"]


def test_the_graph_sees_local_relative_absolute_and_package_imports(tmp_path):
    pkg = tmp_path / "fake"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import thing\n    return thing\n")
    (pkg / "sub" / "__init__.py").write_text("from .inner import thing\n")
    (pkg / "sub" / "inner.py").write_text("def thing():\n    import fake.b\n")
    (pkg / "b.py").write_text("from . import a\n")
    graph = _import_graph(pkg)
    assert graph == {"fake": {"fake.a"}, "fake.a": {"fake.sub"}, "fake.sub": {"fake.sub.inner"},
                     "fake.sub.inner": {"fake.b"}, "fake.b": {"fake.a"}}
    assert _find_cycle(graph) == ["fake.a", "fake.sub", "fake.sub.inner", "fake.b", "fake.a"]
    assert _find_cycle(_import_graph(pkg, pending={"b.py"})) is None  # a pending file is left out
    (pkg / "c.py").write_text("from .sub.inner import thing\n")  # entering sub from outside runs its __init__
    (pkg / "sub" / "d.py").write_text("from . import thing\nfrom .inner import thing\n")  # a name of sub's __init__
    graph = _import_graph(pkg)
    assert graph["fake.c"] == {"fake.sub", "fake.sub.inner"}
    assert graph["fake.sub.d"] == {"fake.sub", "fake.sub.inner"}
