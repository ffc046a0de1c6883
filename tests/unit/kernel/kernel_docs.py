"""Helpers of the kernel tests: re-check a document through the CLI's main(argv), find a
condition or its problems in a check document."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any


def recheck_main(doc: Any, tmp_path: Path, raw: str | None = None) -> tuple[int, str, str]:
    from rnmpc_verify.cli import main

    f = tmp_path / "doc.json"
    f.write_text(raw if raw is not None else json.dumps(doc))
    out, err = io.StringIO(), io.StringIO()
    rc = main(["recheck", str(f)], out=out, err=err)
    return rc, out.getvalue(), err.getvalue()


def cond(doc: dict[str, Any], cid: str) -> dict[str, Any]:
    return next(c for c in doc["conditions"] if c["id"] == cid)


def problems(doc: dict[str, Any], cid: str, reading: str) -> list[dict[str, Any]]:
    ev = cond(doc, cid)["readings"][reading]["evidence"]
    return ev["engines"]["problems"] if ev["kind"] == "closed_form" else ev["problems"]


def _steps(path: str) -> list[tuple[int, int]]:
    out, i = [], 0
    while i < len(path):
        if path[i] == "[":
            j = path.index("]", i)
            d, s = path[i + 1 : j].split(".")
            out.append((int(d), int(s)))
            i = j + 1
        else:
            out.append(divmod(ord(path[i]) - 97, 2))
            i += 1
    return out


def tree_of(leaves: list[str]) -> str:
    """A region's ``tree`` (preorder: a split as its coordinate, a leaf as its reason, the lower
    half first) from leaves written as the engine names cells, "path/reason" ("ac/o": lower half
    of coordinate 0, then of 1; "[13.1]" a step past the letters). Written apart from the
    engine's encoder, so a test of the kernel does not lean on it. ValueError unless the leaves
    are exactly one complete tree."""
    nodes: dict[tuple, str | int] = {}
    for leaf in leaves:
        path, _, why = leaf.rpartition("/")
        steps = _steps(path)
        for k, (d, _) in enumerate(steps):
            if nodes.setdefault(tuple(steps[:k]), d) != d:
                raise ValueError(f"not one tree at {steps[:k]}")
        if nodes.setdefault(tuple(steps), why) != why:
            raise ValueError(f"leaf {path!r} twice or also split")
    out: list[str] = []

    def walk(node: tuple) -> None:
        if node not in nodes:
            raise ValueError(f"a gap at {node}")
        v = nodes[node]
        if isinstance(v, str):
            out.append(v)
            return
        out.append(str(v))
        walk((*node, (v, 0)))
        walk((*node, (v, 1)))

    walk(())
    return " ".join(out)


def _path_text(steps: list[tuple[int, int]]) -> str:
    return "".join(chr(97 + 2 * d + s) if d < 13 else f"[{d}.{s}]" for d, s in steps)


def leaves_of(tree: str) -> list[str]:
    """The leaves of a region's ``tree`` as "path/reason", in preorder (the inverse of
    :func:`tree_of`; "?" cells included). Written apart from the kernel's reader. ValueError
    unless the text is exactly one complete tree."""
    tokens = tree.split(" ")
    out: list[str] = []
    stack: list[list[tuple[int, int]]] = [[]]
    i = 0
    while stack:
        if i == len(tokens):
            raise ValueError(f"the tree ends after {i} nodes")
        steps, tok = stack.pop(), tokens[i]
        i += 1
        if tok.isascii() and tok.isdigit():
            d = int(tok)
            stack += [[*steps, (d, 1)], [*steps, (d, 0)]]
        else:
            out.append(f"{_path_text(steps)}/{tok}")
    if i != len(tokens):
        raise ValueError(f"{len(tokens) - i} nodes after the tree")
    return out
