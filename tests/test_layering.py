"""The subpackages form a layered graph: no import cycle between them, deferred imports included."""

import ast
import pathlib

import hoverlab

ROOT = pathlib.Path(hoverlab.__file__).parent


UNITS = {p.stem if p.is_file() else p.name for p in ROOT.iterdir() if p.suffix == ".py" or (p / "__init__.py").exists()}


def _unit(module: str) -> str:
    """The subpackage (or top-level private module) a dotted module name belongs to; names imported from the
    package itself (``from hoverlab import HoverlabError``) count as the package."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in UNITS else "hoverlab"


def import_graph() -> dict[str, set[str]]:
    """unit -> units it imports, from every ``import``/``from`` statement anywhere in its files."""
    graph: dict[str, set[str]] = {}
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        module = ".".join(rel.parts)
        if path.name == "__init__.py":
            module = module[: -len(".__init__")]
        package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
        unit = _unit(module)
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[: len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                targets = [target]
                if not node.module:  # from .. import x, y -> the submodules (or names) x, y
                    targets = [f"{target}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                if t.startswith("hoverlab"):
                    other = _unit(t)
                    if other != unit:
                        graph.setdefault(unit, set()).add(other)
    return graph


def find_cycle(graph):
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_no_import_cycle_between_subpackages():
    graph = import_graph()
    assert "engine" in graph and "models" in graph  # the graph was read
    cycle = find_cycle({k: v - {"hoverlab", "_validate", "_block"} for k, v in graph.items()})
    assert cycle is None, f"import cycle between subpackages: {' -> '.join(cycle)}"


def test_the_engine_sits_below_the_models_and_controllers():
    graph = import_graph()
    assert graph.get("engine", set()) <= {"_validate"}
    assert "validity" not in graph
