"""The terminal form of ``rnmpc-verify check --box`` (:mod:`rnmpc_verify.box`), rendered from the
box document (:mod:`rnmpc_verify.documents.box`)."""

from __future__ import annotations

from typing import Any

__all__ = ["render_box"]


def _v(x: Any) -> str:
    return f"{x:.6g}" if isinstance(x, float) else repr(x)


def _pieces(xs: list[list[float]]) -> str:
    return ", ".join(f"[{_v(a)}, {_v(b)}]" for a, b in xs) or "nowhere"


def _summary(doc: dict[str, Any], value: float, cid: str, reading: str) -> str:
    check = next(p["check"] for p in doc["probes"] if p["value"] == value)
    cond = next(c for c in check["conditions"] if c["id"] == cid)
    return str(cond["readings"][reading]["summary"])


def render_box(doc: dict[str, Any]) -> str:
    d = doc["design_file"]
    values = ", ".join(_v(p["value"]) for p in doc["probes"])
    out = [
        f"box of {d.get('name', '?')}: {doc['key']} in [{_v(doc['lo'])}, {_v(doc['hi'])}], every value; "
        f"checked at {values}"
    ]
    for e in doc["conditions"]:
        head = f"{e['condition']}[{e['reading']}]: {e['verdict']} over the box (route {e['route']})"
        if e["verdict"] != "holds":
            head += f"; its claim holds on {_pieces(e['claim_holds_on'])}"
            if e["verdict"] == "not established" or e["holds_on"] != e["claim_holds_on"]:
                head += f", with its premises on {_pieces(e['holds_on'])}"
            if e["fails_on"]:
                head += f"; fails on {_pieces(e['fails_on'])}"
        out.append(head)
        if e["refuted_at"] is not None:
            why = _summary(doc, e["refuted_at"], e["condition"], e["reading"])
            out.append(f"  refuted at {doc['key']} = {_v(e['refuted_at'])}: {why}")
        if e["route"] == "monotone" and e["route_notes"]:
            # the one step of the route that is argued, not computed: say so beside the verdict
            out.append(
                "  rests on the condition's declared monotone argument (a proof in words beside "
                f"the condition, not machine-checked): {e['route_notes'][0]}"
            )
            out.extend(f"  {line}" for line in e["route_notes"][1:])
        elif e["route"] in ("none", "point") or e["verdict"] != "holds":
            out.append(f"  {e['route_notes'][0]}")
        if e["fixed"]:
            out.append(f"  held at the upper end: {e['fixed']}")
    n = sum(e["verdict"] == "holds" for e in doc["conditions"])
    argued = sum(e["verdict"] == "holds" and e["route"] == "monotone" for e in doc["conditions"])
    tail = f" ({argued} of them through a declared monotone argument)" if argued else ""
    out.append(f"{n} of {len(doc['conditions'])} condition readings hold over the whole box{tail}")
    return "\n".join(out) + "\n"
