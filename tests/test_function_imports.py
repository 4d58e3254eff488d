"""No function-level imports outside an explicit allow-list (issue 13 item 4).

A static check: an ``import`` inside a function is allowed only for an optional dependency, a
heavy library on a rarely used path, or the CLI's subcommand machinery (lazy so that
``canav --help`` stays fast). Everything else is imported at module level, where the import
graph and a reader see it. Each allowed import says why in a trailing comment.
"""

from __future__ import annotations

import ast
from pathlib import Path

import canav_verify

PACKAGE = Path(canav_verify.__file__).parent

# (module file, imported module) -> why it stays inside a function
ALLOWED = {
    ("channel/discs.py", "cvxpy"): "heavy (~0.7 s); only when cells need an enclosing disc",
    ("channel/plot.py", "matplotlib"): "heavy; the checker and certify load channel, never plot",
    ("sweep/run.py", "canav_verify.sweep.plots"): "pulls in the report package: plots only",
    ("sweep/executors.py", "distributed"): "optional: the dask extra",
}
# every lazy import of cli.py: the subcommands' machinery, loaded by the subcommand that runs
ALLOWED_FILES = {"cli.py"}


def function_imports(source: str) -> list[tuple[int, str, str]]:
    """``(line, imported module, first source line)`` of every import inside a function."""
    tree = ast.parse(source)
    lines = source.splitlines()
    seen, out = set(), []
    for fn in ast.walk(tree):
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.Import | ast.ImportFrom) and id(node) not in seen:
                seen.add(id(node))
                names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                         else ["." * node.level + (node.module or "")])
                out += [(node.lineno, n, lines[node.lineno - 1]) for n in names]
    return out


def _allowed(rel: str, module: str) -> bool:
    return any(rel == f and (module == m or module.startswith(m + "."))
               for f, m in ALLOWED)


def _all_function_imports():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        for line, module, text in function_imports(path.read_text(encoding="utf-8")):
            yield rel, line, module, text


def test_the_finder_sees_nested_and_method_imports():
    src = ("import os\n"
           "def f():\n    import json\n    def g():\n        from a.b import c  # why\n"
           "class K:\n    def m(self):\n        from . import x\n")
    assert function_imports(src) == [(3, "json", "    import json"),
                                     (5, "a.b", "        from a.b import c  # why"),
                                     (8, ".", "        from . import x")]
    assert _allowed("sweep/executors.py", "distributed")
    assert not _allowed("sweep/executors.py", "dask_extra")


def test_no_function_level_import_outside_the_allow_list():
    bad = [f"{rel}:{line} {module}" for rel, line, module, _ in _all_function_imports()
           if rel not in ALLOWED_FILES and not _allowed(rel, module)]
    assert not bad, "move these to module level (or allow-list them with a reason): " + str(bad)


def test_every_allowed_import_says_why():
    silent = [f"{rel}:{line}" for rel, line, module, text in _all_function_imports()
              if rel not in ALLOWED_FILES and "  # " not in text]
    assert not silent, silent


def test_the_allow_list_only_names_imports_that_exist():
    """An entry whose import is gone must leave ALLOWED (the list only shrinks)."""
    present = {(rel, module) for rel, _, module, _ in _all_function_imports()}
    stale = [k for k in ALLOWED
             if not any(r == k[0] and (m == k[1] or m.startswith(k[1] + ".")) for r, m in present)]
    assert not stale, stale
    assert ALLOWED_FILES <= {p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")}
