"""Data flows down: no import circle among the modules of ``suspension_env``,
``baselines``, ``agents`` and ``reports``, and no import that runs up a floor (physics ->
envs -> baselines -> agents -> reports, the documents on top; the physics layer never
imports gymnasium; inside ``agents``, seeds
and config -> runs -> policy -> training and the Ray task pool -> the evaluation
protocol -> statistics -> tables -> the command lines).  Read from the source with
``ast`` (every import, module level or inside a function), so a lazy import counts
too."""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGES = ("suspension_env", "baselines", "agents", "reports")
#: floors, lowest first: a module may import only from its own floor or below
FLOORS = ("suspension_env.physics", "suspension_env.envs", "baselines", "agents", "reports")
#: the floors inside ``agents``, lowest first (modules, or the package itself, which
#: re-exports ``load_policy``); every other module of ``agents`` is a command line, on top
AGENT_FLOORS = (("agents.seeds", "agents.config", "agents.metrics"), ("agents.runs", "agents.zoo"),
                ("agents.policy", "agents"),
                ("agents.training", "agents.ray_tasks", "agents.episode_logging"),
                ("agents.protocol", "agents.pareto", "agents.curves"), ("agents.stats",),
                ("agents.tables",))


def _module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: pathlib.Path) -> set[str]:
    """The absolute names of the modules ``path`` imports (relative ones resolved)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if node.module:  # (``from . import x`` imports the submodule x, not the package)
                out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)
    return out


def _graph() -> dict[str, set[str]]:
    files = [p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")]
    modules = {_module_name(p): p for p in files}
    return {m: {i for i in _imports(p) if i in modules and i != m} for m, p in modules.items()}


def _floor(module: str) -> int | None:
    for k, prefix in enumerate(FLOORS):
        if module == prefix or module.startswith(prefix + "."):
            return k
    return None


def test_no_import_circle():
    graph = _graph()
    # (Tarjan's strongly connected components: a component of two or more is a circle)
    index, low, stack, on, circles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                circles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    assert not circles, f"import circles: {circles}"


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_runs_up_a_floor(package):
    bad = []
    for p in (ROOT / package).rglob("*.py"):
        me = _module_name(p)
        mine = _floor(me)
        for imp in _imports(p):
            theirs = _floor(imp)
            if mine is not None and theirs is not None and theirs > mine:
                bad.append((me, imp))
            if me.startswith("suspension_env.physics") and imp.split(".")[0] == "gymnasium":
                bad.append((me, imp))
    assert not bad, f"imports that run up a floor: {bad}"


@pytest.mark.parametrize("package", ("suspension_env", "baselines", "agents"))
def test_reports_are_on_top(package):
    """The library never imports the documents: a design check returns data, a command
    line of ``agents`` returns what it computed, and ``reports`` writes it down."""
    graph = _graph()
    bad = [(me, imp) for me, imps in graph.items() if me.split(".")[0] == package
           for imp in imps if imp.split(".")[0] == "reports"]
    assert not bad, f"imports of reports/ from below it: {bad}"
    assert any(m.split(".")[0] == "reports" for m in graph), "no reports package read"


def _agent_floor(module: str) -> int:
    for k, members in enumerate(AGENT_FLOORS):
        if module in members:
            return k
    return len(AGENT_FLOORS)  # a command line


def test_agents_floors():
    """Inside ``agents``: the library floors import only from below, and the command
    lines (benchmark, search, tuning, cluster, cli, convert, export) sit on top."""
    graph = _graph()
    bad = [(me, imp) for me, imps in graph.items() if me.split(".")[0] == "agents"
           for imp in imps if imp.split(".")[0] == "agents"
           and _agent_floor(imp) > _agent_floor(me)]
    assert not bad, f"imports that run up a floor of agents/: {bad}"
    # every named floor module exists (a renamed module must be renamed here too)
    named = {m for members in AGENT_FLOORS for m in members}
    assert named <= set(graph), sorted(named - set(graph))
