"""The terminal form of ``rnmpc-verify check --box`` (:mod:`rnmpc_verify.box`)."""

from __future__ import annotations

from typing import Any

__all__ = ["render_box"]


def _v(x: Any) -> str:
    return f"{x:.6g}" if isinstance(x, float) else repr(x)


def _pieces(xs: list[list[float]]) -> str:
    return ", ".join(f"[{_v(a)}, {_v(b)}]" for a, b in xs) or "nowhere"


def render_box(b: Any) -> str:
    d, box = b.design, b.box
    values = ", ".join(_v(v) for v, _ in b.probes)
    out = [
        f"box of {d.name} ({d.source}): {box.key} in [{_v(box.lo)}, {_v(box.hi)}], every value; "
        f"checked at {values}"
    ]
    for e in b.entries:
        head = f"{e['condition']}[{e['reading']}]: {e['verdict']} over the box (route {e['route']})"
        if e["verdict"] != "holds":
            head += f"; its claim holds on {_pieces(e['claim_holds_on'])}"
            if e["verdict"] == "not established" or e["holds_on"] != e["claim_holds_on"]:
                head += f", with its premises on {_pieces(e['holds_on'])}"
            if e["fails_on"]:
                head += f"; fails on {_pieces(e['fails_on'])}"
        out.append(head)
        if e["refuted_at"] is not None:
            cl = b.probe(e["refuted_at"])
            res = cl.condition(e["condition"]).readings[e["reading"]]
            summary = cl.condition(e["condition"]).spec.summary(res.own())
            out.append(f"  refuted at {box.key} = {_v(e['refuted_at'])}: {summary}")
        if e["route"] in ("none", "point") or e["verdict"] != "holds":
            out.append(f"  {e['route_notes'][0]}")
        if e["fixed"]:
            out.append(f"  held at the upper end: {e['fixed']}")
    n = sum(e["verdict"] == "holds" for e in b.entries)
    out.append(f"{n} of {len(b.entries)} condition readings hold over the whole box")
    return "\n".join(out) + "\n"
