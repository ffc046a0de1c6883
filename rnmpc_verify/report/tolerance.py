"""The terminal form of ``rnmpc-verify tolerance`` (:mod:`rnmpc_verify.tolerance`)."""

from __future__ import annotations

from typing import Any

__all__ = ["render_tolerance"]

_KIND = {
    "refuted": "refuted",
    "gap": "not decided (a stated gap)",
    "invalid": "the design file's own range",
    "searched": "none found within the search",
}


def _v(x: Any) -> str:
    return f"{x:.6g}" if isinstance(x, float) else repr(x)


def render_tolerance(t: Any) -> str:
    d = t.design
    who = "every condition" if len(t.targets) > 3 else ", ".join(t.targets)
    out = [f"tolerance of {d.name} ({d.source}): {who} in the {', '.join(t.readings)} reading(s)"]
    if t.base.outcome != "holds":
        out.append(
            f"the file's values are outside: {t.base.reason}; name conditions that hold with --condition"
        )
        return "\n".join(out) + "\n"
    for p in t.parameters:
        out.append(f"{p.key} = {_v(p.value)}")
        for e in p.ends:
            inside = f"holds at {_v(e.inside.value)} (certified)"
            if e.outside is None:
                out.append(f"  {e.side:<5}  {inside}; no end found out to that value ({_KIND[e.kind]})")
                continue
            out.append(
                f"  {e.side:<5}  {inside}; {_KIND[e.kind]} at {_v(e.outside.value)}: {e.outside.reason}"
            )
        lo = next(e for e in p.ends if e.side == "lower")
        hi = next(e for e in p.ends if e.side == "upper")
        out.append(
            f"  decided at {len(p.probes) + 1} values in [{_v(lo.inside.value)}, {_v(hi.inside.value)}]; "
            "the values between them are not proved (no parameter box)"
        )
    return "\n".join(out) + "\n"
