"""The package's import graph, read from the source with ast: no import circles, and no pipeline stage imports a later one (the README's Pipeline table says which module is in which stage).

An import counts when it runs at import time: at module level (inside `try`,
`if` and class bodies too), not under `if TYPE_CHECKING:` and not inside a
function. A function-level import is how a driver calls a later stage on
demand (notation/report.py's evaluate_script, sign.py's run_program); it
cannot make an import fail half-way, which is what a circle does.
A module named in a row's module column (a path, or a folder for a whole
package) is in that row's stage; any other module (diagnostics, the STEP
language beside the parser, the motion library, ...) is shared and may be
imported by every stage. Stages are ordered by their number: 0, 0b, 1, ... 7.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "step2vrml"


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _targets(module: str, node: ast.Import | ast.ImportFrom) -> set[str]:
    """The package modules an import statement of `module` loads (a name imported from a package may be a submodule)."""
    if isinstance(node, ast.Import):
        return {a.name for a in node.names if a.name in MODULES}
    if node.level:
        base = module.split(".")
        if not MODULES[module].name == "__init__.py":
            base.pop()
        base = base[: len(base) - (node.level - 1)]
        source = ".".join(base + ([node.module] if node.module else []))
    else:
        source = node.module or ""
    found = {f"{source}.{a.name}" for a in node.names if f"{source}.{a.name}" in MODULES}
    if source in MODULES and len(found) < len(node.names):
        found.add(source)
    return found


def _import_time(module: str, body: list[ast.stmt]) -> set[str]:
    out: set[str] = set()
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out |= _targets(module, node)
        elif isinstance(node, ast.If):
            if not _is_type_checking(node):
                out |= _import_time(module, node.body) | _import_time(module, node.orelse)
        elif isinstance(node, (ast.Try, ast.With, ast.ClassDef)):
            for field in ("body", "orelse", "finalbody"):
                out |= _import_time(module, getattr(node, field, []))
            for handler in getattr(node, "handlers", []):
                out |= _import_time(module, handler.body)
    return out


GRAPH = {m: _import_time(m, ast.parse(p.read_text(encoding="utf-8")).body) - {m} for m, p in MODULES.items()}


def _cycle() -> list[str] | None:
    """One import circle as a path of module names, or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        path.append(m)
        for n in sorted(GRAPH[m]):
            if state.get(n) == 1:
                return path[path.index(n):] + [n]
            if n not in state:
                found = visit(n)
                if found:
                    return found
        state[m] = 2
        path.pop()
        return None

    for m in sorted(GRAPH):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def _stages() -> tuple[dict[str, str], list[str]]:
    """(module -> stage label, the README paths that name no module) from the README's Pipeline table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    table = text[text.index("## Pipeline"):]
    rows = [line for line in table.splitlines()[:40] if re.match(r"\| \d+b?\. ", line)]
    assert len(rows) >= 8, "the README's Pipeline table has moved or changed shape"
    stage_of: dict[str, str] = {}
    missing: list[str] = []
    for row in rows:
        label, cell = [c.strip() for c in row.strip().strip("|").split("|")][:2]
        base = None  # the folder of the row's first step2vrml/ path: where the row's bare names live
        for name in re.findall(r"`([^`]+)`", cell):
            if not (name.endswith(".py") or name.endswith("/")):
                continue  # a grammar, a template folder
            if name.startswith("step2vrml/"):
                tried = [name]
            else:
                tried = ([base + name] if base else []) + ["step2vrml/" + name]
            for candidate in tried:
                dotted = candidate.rstrip("/").removesuffix(".py").replace("/", ".")
                if dotted in MODULES and (name.endswith(".py") or MODULES[dotted].name == "__init__.py"):
                    inside = [m for m in MODULES if m == dotted or (name.endswith("/") and m.startswith(dotted + "."))]
                    for m in inside:
                        stage_of.setdefault(m, label)
                    if base is None and name.startswith("step2vrml/"):
                        base = candidate if candidate.endswith("/") else candidate.rsplit("/", 1)[0] + "/"
                    break
            else:
                if not name.startswith("templates"):
                    missing.append(f"{label}: {name}")
    return stage_of, missing


def _rank(label: str) -> tuple[int, str]:
    number = re.match(r"(\d+)(b?)\.", label)
    return int(number.group(1)), number.group(2)


def test_the_graph_sees_the_package():
    """The reader finds the package's modules and their imports (a graph of nothing would pass everything)."""
    assert {"step2vrml.evaluate", "step2vrml.operators", "step2vrml.step.engine", "step2vrml.step.control"} <= set(MODULES)
    assert "step2vrml.operators" in GRAPH["step2vrml.evaluate"]
    assert "step2vrml.step.control" in GRAPH["step2vrml.step.engine"]
    assert "step2vrml.motion.quat" in GRAPH["step2vrml.motion.kinematics"]  # `from . import quat`


def test_no_import_circles():
    cycle = _cycle()
    assert cycle is None, "an import circle: " + " -> ".join(cycle)


def test_the_readme_names_only_modules_that_exist():
    _, missing = _stages()
    assert not missing, f"the Pipeline table names modules that do not exist: {missing}"


def test_no_stage_imports_a_later_one():
    stage_of, _ = _stages()
    assert stage_of["step2vrml.evaluate"].startswith("4.") and stage_of["step2vrml.check"].startswith("3.")
    later = sorted(f"{m} ({stage_of[m]}) imports {n} ({stage_of[n]})"
                   for m, targets in GRAPH.items() if m in stage_of
                   for n in targets if n in stage_of and _rank(stage_of[n]) > _rank(stage_of[m]))
    assert not later, "a stage imports a later one:\n" + "\n".join(later)


def test_a_circle_and_a_later_stage_would_be_seen():
    """The checks themselves: a circle made by hand is found, and stage 3 importing stage 4 is ranked later."""
    saved = {m: set(t) for m, t in GRAPH.items()}
    try:
        GRAPH["step2vrml.diagnostics"].add("step2vrml.cache")
        GRAPH["step2vrml.cache"].add("step2vrml.diagnostics")
        assert _cycle() is not None
    finally:
        GRAPH.clear()
        GRAPH.update(saved)
    assert _rank("4. evaluate") > _rank("3. check") and _rank("0b. realise") > _rank("0. notation")
    assert _rank("1. parse") > _rank("0b. realise")
