"""No import cycles in the package, not even hidden in function-level imports (issue 13 item 4).

A static check: every ``import`` of a package module, at module level or inside a function, is
an edge of the import graph, and so is the implicit import of that module's parent packages
(imports under ``if TYPE_CHECKING:`` never run and are left out; so is a module's import of its
own parent packages, which Python always imports first). The
graph's strongly connected components must all be single modules.
"""

from __future__ import annotations

import ast
from pathlib import Path

import canav_verify

PACKAGE = Path(canav_verify.__file__).parent
# Cycles still being removed (none: codegen/logphi went in round 4). The second test fails once
# a listed cycle is gone, so that its entry is deleted with it.
KNOWN: set[frozenset[str]] = set()


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = p.relative_to(PACKAGE.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _type_checking_nodes(tree) -> set[int]:
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for b in node.body for n in ast.walk(b)}
    return skip


def _targets(node, module: str, is_package: bool, mods) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = node.module or ""
    if node.level:
        parts = module.split(".") if is_package else module.split(".")[:-1]
        parts = parts[:len(parts) - (node.level - 1)]
        base = ".".join(parts + ([base] if base else []))
    subs = [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in mods]
    return subs + ([base] if len(subs) < len(node.names) else [])


def import_graph() -> dict[str, set[str]]:
    """Edges ``module -> imported package module`` (module level and function level)."""
    mods = _modules()
    graph = {m: set() for m in mods}
    for m, path in mods.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom) or id(node) in skip:
                continue
            for t in _targets(node, m, path.name == "__init__.py", mods):
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if t and t != m and not m.startswith(t + "."):
                    graph[m].add(t)
                # importing a.b.c runs a.b's __init__ first: an edge to every parent package
                # that is not one of m's own (report -> simulate.system -> simulate/__init__)
                p = t.rpartition(".")[0] if t else ""
                while p and p != "canav_verify":
                    if p in mods and p != m and not m.startswith(p + "."):
                        graph[m].add(p)
                    p = p.rpartition(".")[0]
    return graph


def cycles(graph) -> list[frozenset]:
    """The strongly connected components with more than one module (Tarjan, iterative)."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = set()
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.add(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(frozenset(comp))
    return out


def test_the_cycle_finder_finds_cycles():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}}
    assert cycles(g) == [frozenset({"a", "b", "c"})]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_function_level_imports():
    g = import_graph()
    assert "canav_verify.bounds.contractor" in g["canav_verify.bounds.engine"]  # module level
    assert "canav_verify.certificates.certify" in g["canav_verify.certificates.bundled"]  # in a def
    assert len(g) > 50 and sum(map(len, g.values())) > 100


def test_no_import_cycles():
    found = set(cycles(import_graph()))
    assert found - KNOWN == set(), sorted(sorted(c) for c in found - KNOWN)


def test_known_cycles_are_still_there():
    """A known cycle that is gone must leave KNOWN (the list only shrinks)."""
    found = set(cycles(import_graph()))
    assert KNOWN <= found, sorted(sorted(c) for c in KNOWN - found)
