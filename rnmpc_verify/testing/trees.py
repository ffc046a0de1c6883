"""An independent reader and writer of interval certificates' trees (check document schema 4), for
tests and for comparing documents: written apart from the engine's writer
(``certify.interval.tree_text``) and the kernel's reader (``kernel.certs``), so a test of either
does not lean on the other.

A tree is its nodes in preorder, the lower half first, one space between nodes: a split as the
index of the coordinate it halves, a leaf as its reason. A leaf outside the tree is named as the
engine names cells, "path/reason": one letter per step, "a" + 2 d + side for d < 13, "[d.side]"
past the letters ("ac/o": the lower half of coordinate 0, then of coordinate 1).
"""

from __future__ import annotations

__all__ = ["step_text", "path_steps", "tree_of", "leaves_of"]


def step_text(d: int, side: int) -> str:
    """One step of a leaf's path: halve coordinate ``d``, keep its lower (0) or upper (1) half."""
    return chr(97 + 2 * d + side) if d < 13 else f"[{d}.{side}]"


def path_steps(path: str) -> list[tuple[int, int]]:
    """The (coordinate, side) steps of a leaf's path."""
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
    """The tree whose leaves are ``leaves`` ("path/reason", any order). ValueError unless they
    are exactly the leaves of one complete tree."""
    nodes: dict[tuple[tuple[int, int], ...], str | int] = {}
    for leaf in leaves:
        path, _, why = leaf.rpartition("/")
        steps = path_steps(path)
        for k, (d, _) in enumerate(steps):
            if nodes.setdefault(tuple(steps[:k]), d) != d:
                raise ValueError(f"not one tree at {steps[:k]}")
        if nodes.setdefault(tuple(steps), why) != why:
            raise ValueError(f"leaf {path!r} twice or also split")
    out: list[str] = []

    def walk(node: tuple[tuple[int, int], ...]) -> None:
        if node not in nodes:
            raise ValueError(f"a gap at {node}")
        v = nodes[node]
        out.append(str(v))
        if isinstance(v, int):
            walk((*node, (v, 0)))
            walk((*node, (v, 1)))

    walk(())
    return " ".join(out)


def leaves_of(tree: str) -> list[str]:
    """The leaves of ``tree`` as "path/reason", in preorder ("?" cells included; the inverse of
    :func:`tree_of`). ValueError unless the text is exactly one complete tree."""
    tokens = tree.split(" ")
    out: list[str] = []
    stack = [""]
    i = 0
    while stack:
        if i == len(tokens):
            raise ValueError(f"the tree ends after {i} nodes")
        path, tok = stack.pop(), tokens[i]
        i += 1
        if tok.isascii() and tok.isdigit():
            d = int(tok)
            stack += [path + step_text(d, 1), path + step_text(d, 0)]
        else:
            out.append(f"{path}/{tok}")
    if i != len(tokens):
        raise ValueError(f"{len(tokens) - i} nodes after the tree")
    return out
