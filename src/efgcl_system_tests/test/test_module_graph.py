"""No import cycles among the workspace's modules, counting imports inside functions (a lazy import hides a
cycle from Python, not from a reader)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def _modules():
    out = {}
    for pkg_dir in sorted((ROOT / "src").glob("*/*/__init__.py")):
        pkg = pkg_dir.parent
        for path in pkg.rglob("*.py"):
            rel = path.relative_to(pkg.parent).with_suffix("")
            name = ".".join(rel.parts)
            out[name.removesuffix(".__init__")] = path
    return out


def _imports(name: str, path: Path, known) -> set:
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in known and t != name}
    return found


def test_no_import_cycles():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    assert "efgcl_train.train" in graph and "efgcl_train.calibration" in graph
    state, cycles = {}, []

    def visit(node, stack):
        state[node] = "open"
        for dep in sorted(graph[node]):
            if dep.startswith(node + "."):  # a package importing its own submodules is no cycle
                continue
            if state.get(dep) == "open":
                cycles.append(stack[stack.index(dep) :] + [dep] if dep in stack else [node, dep])
            elif dep not in state:
                visit(dep, stack + [dep])
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    cycles = [c for c in cycles if not all(m.rpartition(".")[0] == c[0] or m == c[0] for m in c)]
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)
