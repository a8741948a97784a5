"""The house: no import cycle between the project's modules, counting the imports made inside functions (a
function-local import cannot hide a cycle), and planning runs once per flight."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("aircraft", "controller", "fdm_bridge", "testbed")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Every project module ``path`` imports, at top level or inside a function (``from a import b`` counts
    a.b when that is a module, else a)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in modules)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                full = f"{node.module}.{a.name}"
                if full in modules:
                    out.add(full)
                elif node.module in modules:
                    out.add(node.module)
    return out


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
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
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_import_cycle_between_modules_even_through_function_local_imports():
    modules = _modules()
    graph = {m: {i for i in _imports(p, modules) if i != m and not m.startswith(i + ".")} for m, p in modules.items()}
    assert graph.get("testbed.flight.run")  # the scan sees the imports
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_a_flight_plans_its_formation_once(monkeypatch, tmp_path):
    import testbed.plan.flight_plan as flight_plan
    from testbed.cli.main import main

    calls = []
    real = flight_plan.plan_formation

    def counting(scenario):
        calls.append(scenario.name)
        return real(scenario)

    monkeypatch.setattr(flight_plan, "plan_formation", counting)
    scenario = ROOT / "scenarios" / "paper_diamond.yaml"
    args = ["run", str(scenario), "--plant", "simplified", "--duration", "1", "--no-plots"]
    assert main([*args, "--out", str(tmp_path / "run"), "--quiet"]) == 0
    assert calls == ["paper_diamond"]
    calls.clear()
    assert main(["check", str(scenario)]) == 0
    assert calls == ["paper_diamond"]
