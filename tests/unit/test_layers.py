"""The statement layer sits below the engines and the kernel's binding: no import cycle spans
certify, kernel, pathfollow and theory, and no path-following condition is found by its id.

The statements are ``theory``, the path-following modules (all but ``repair``, which runs the
checklist) and ``certify.problem``. They may use the kernel's arithmetic (``kernel.expr``,
``kernel.arith``, ``kernel.margins``: the exact sign of a constant, which an eps_f of (23) or a
closed form's verdict needs), which imports nothing of the toolkit above its errors. Every import
counts, those inside functions too: a lazy import is a cycle all the same.
"""

from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import rnmpc_verify

PKG = Path(rnmpc_verify.__file__).parent
LAYERED = ("certify", "kernel", "pathfollow", "theory")
# the kernel's arithmetic, and the printer its grammar reads sympy's text with (printing imports
# only sympy: a leaf below every layer)
ARITHMETIC = {
    "rnmpc_verify.kernel.expr",
    "rnmpc_verify.kernel.arith",
    "rnmpc_verify.kernel.margins",
    "rnmpc_verify.kernel.printing",
}


def _name(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(name: str) -> bool:
    p = PKG.parent.joinpath(*name.split("."))
    return p.with_suffix(".py").exists() or (p / "__init__.py").exists()


def _imports(path: Path, top_level_only: bool = False) -> set[str]:
    """Every rnmpc_verify module ``path`` imports, anywhere in it (a name imported from a package
    counts as its submodule where one is so named); only its module-level ones on request."""
    me = _name(path)
    here = me.split(".") if path.name == "__init__.py" else me.split(".")[:-1]
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    out: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("rnmpc_verify")}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(here[: len(here) - node.level + 1] + ([base] if base else []))
            if not base.startswith("rnmpc_verify"):
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                out.add(sub if _is_module(sub) else base)
    return out


def _graph(top_level_only: bool = False) -> dict[str, set[str]]:
    return {_name(p): _imports(p, top_level_only) for p in PKG.rglob("*.py")}


def _statement(name: str) -> bool:
    parts = name.split(".")
    if name == "rnmpc_verify.certify.problem" or parts[1:2] == ["theory"]:
        return True
    return parts[1:2] == ["pathfollow"] and name != "rnmpc_verify.pathfollow.repair"


def _package(name: str) -> str:
    return name.split(".")[1] if "." in name else ""


def test_statements_import_no_engine_and_no_kernel_binding() -> None:
    """A statement imports, of certify and kernel, only certify.problem and the kernel's arithmetic."""
    bad = {
        m: sorted(
            t
            for t in targets
            if _package(t) in ("certify", "kernel") and not _statement(t) and t not in ARITHMETIC
        )
        for m, targets in _graph().items()
        if _statement(m)
    }
    assert not {m: t for m, t in bad.items() if t}, bad


def test_the_kernel_arithmetic_imports_nothing_above_it() -> None:
    g = _graph()
    assert not [t for t in g["rnmpc_verify.kernel.printing"] if t.startswith("rnmpc_verify")]
    bad = {
        m: sorted(t for t in g[m] if t not in ARITHMETIC and t != "rnmpc_verify.errors") for m in ARITHMETIC
    }
    assert not {m: t for m, t in bad.items() if t}, bad


def test_no_import_cycle_spans_two_of_certify_kernel_pathfollow_theory() -> None:
    """Strongly connected components of the module graph (every import, lazy ones too; importing
    a.b.c first runs a.b's __init__, so what that imports at module level counts as imported):
    none reaches across two of the four."""
    g, top = _graph(), _graph(top_level_only=True)
    edges: dict[str, set[str]] = defaultdict(set)
    for m, ts in g.items():
        for t in ts:
            edges[m].add(t)
            parts = t.split(".")
            for i in range(2, len(parts)):
                edges[m] |= {x for x in top.get(".".join(parts[:i]), ()) if x != m}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    sccs: list[set[str]] = []

    def visit(v: str) -> None:  # Tarjan, iterative enough for this graph's depth
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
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
            sccs.append(comp)

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(set(edges) | {w for ws in edges.values() for w in ws}):
        if v not in index:
            visit(v)
    spanning = [sorted(c) for c in sccs if len({_package(m) for m in c} & set(LAYERED)) > 1]
    assert not spanning, spanning


def test_importing_the_statements_loads_no_engine_and_no_kernel_binding() -> None:
    """In a fresh interpreter: every statement module and the registry, and nothing of the
    engines (certify beyond problem), the kernel's binding, the solvers or the simulator."""
    mods = sorted(_name(p) for p in PKG.rglob("*.py") if _statement(_name(p)))
    code = (
        "import importlib, json, sys\n"
        f"for m in {mods!r}: importlib.import_module(m)\n"
        "print(json.dumps(sorted(sys.modules)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    above = [
        m
        for m in loaded
        if (
            _package(m) in ("certify", "kernel")
            and m.count(".") >= 2
            and not _statement(m)
            and m not in ARITHMETIC
        )
        or m.split(".")[0] in ("casadi", "cvxpy", "clarabel")
        or _package(m) in ("sim", "control", "campaign", "report", "obligations")
    ]
    assert not above, above


def test_no_path_following_condition_is_found_by_its_id_or_a_function_name() -> None:
    """No ``getattr(`` and no comparison of an id string in the path-following statements: each
    condition is its own object (the registry finds one by id; a statement never does)."""
    by_id = re.compile(r"\bcid\b|==\s*[\"']pathfollow\.|[\"']pathfollow\.[a-z_]+[\"']\s*(==|!=|in\b)")
    # a function looked up by its name: on a module, or anywhere in the registry's plumbing
    by_name = re.compile(r"getattr\(\s*(conditions|progress|terrain|sensing|legswitch|certificates)\b")
    plumbing = ("condition.py", "conditions.py", "registered.py")
    hits = [
        (p.name, i + 1, line.strip())
        for p in sorted((PKG / "pathfollow").glob("*.py"))
        if p.name != "repair.py"
        for i, line in enumerate(p.read_text().splitlines())
        if by_id.search(line) or by_name.search(line) or (p.name in plumbing and "getattr(" in line)
    ]
    assert not hits, hits


def test_every_path_following_condition_is_an_object_of_its_own_class() -> None:
    from rnmpc_verify.theory import registry

    conds = registry.conditions("path_following")
    assert len({type(c) for c in conds}) == len(conds)
    for c in conds:
        assert type(c).__module__.startswith("rnmpc_verify.pathfollow."), c.id
        assert "function" not in type(c).__dataclass_fields__, c.id
