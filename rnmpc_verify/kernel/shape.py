"""What an evidence object of a check document may hold: every key the kernel knows, no other.

A key the kernel neither checks nor rebuilds could carry anything a reader takes for checked,
so each kind of evidence (by ``kind`` and ``method``, as the engines write it) has a fixed set of
keys and an unknown one is refused (exit 2). Which of them the kernel binds: see
:mod:`.recheck` (problem, point, the counterexample's values and texts, the certificate's
trees of leaves or Gram matrices); the others are the engine's account of its search (counts, notes,
time), shown as such.

:func:`nominal_work` is the enclosure work a document's interval certificates state (leaves x
operations of its compiled expressions x precision), summed before any of it is done (:class:`.certs.Work`).
"""

from __future__ import annotations

from typing import Any

from ..errors import CertificateError

__all__ = ["ENTRY_KEYS", "EVIDENCE_KEYS", "check_entry", "nominal_work"]

#: one for-all problem's entry in a reading's evidence.
ENTRY_KEYS = frozenset(
    {"name", "description", "status", "method", "notes", "max_found", "sup_bound", "elapsed_s", "evidence"}
)
_INTERVAL = frozenset(
    {
        "kind",
        "method",
        "problem",
        "precision_bits",
        "endpoint_precision_bits",
        "box_tightened",
        "reduction",
        "regions",
        "boxes_processed",
        "undecided",
        "undecided_count",
        "undecided_fraction",
        "note",
    }
)
_COUNTEREXAMPLE = frozenset(
    {
        "kind",
        "method",
        "problem",
        "point",
        "point_float",
        "inequality",
        "lhs",
        "lhs_float",
        "rhs",
        "constraints_at_point",
        "found_by",
    }
)
#: one region of an interval certificate: its face and its tree (schema 3's ``leaves`` is no key)
_REGION = frozenset({"fixed", "tree"})
_REASON = frozenset({"kind", "method", "reason"})
#: (kind, method) -> the keys of that evidence ("*": any method).
EVIDENCE_KEYS: dict[tuple[str, str], frozenset[str]] = {
    ("certificate", "interval_bnb"): _INTERVAL,
    ("sampled", "interval_bnb"): _INTERVAL | _REASON,
    ("certificate", "sos"): frozenset(
        {
            "kind",
            "method",
            "problem",
            "polynomial_variables",
            "half_degree",
            "facts",
            "sigma0",
            "multipliers",
            "equality_multipliers",
        }
    ),
    ("sampled", "sos"): _REASON,
    ("sampled", "falsification"): frozenset(
        {"kind", "method", "samples", "feasible_samples", "local_starts", "max_found", "exact_checks"}
    ),
    ("sampled", "chain"): frozenset(
        {
            "kind",
            "method",
            "falsification",
            "interval",
            "undecided_boxes",
            "sos",
            "max_found",
            "undecided_fraction",
        }
    ),
    ("counterexample", "*"): _COUNTEREXAMPLE,
}
_CHAIN_INTERVAL = frozenset({"boxes_processed", "undecided_count", "undecided_fraction", "reduction"})


def _keys(obj: dict, allowed: frozenset[str], where: str) -> None:
    extra = sorted(str(k) for k in obj if k not in allowed)
    if extra:
        raise CertificateError(
            f"{where}: unknown key {extra[0][:40]!r} (the kernel neither checks nor rebuilds it)"
        )


def check_evidence(ev: Any, where: str) -> None:
    """Refuse an evidence object with a key its kind does not have (CertificateError)."""
    if not isinstance(ev, dict):
        raise CertificateError(f"{where}: evidence is an object")
    kind, method = ev.get("kind"), ev.get("method")
    allowed = EVIDENCE_KEYS.get((str(kind), "*")) or EVIDENCE_KEYS.get((str(kind), str(method)))
    if allowed is None and kind == "sampled":  # another sampler's: it proves nothing, says why at most
        allowed = _REASON
    if allowed is None:
        raise CertificateError(
            f"{where}: no evidence of kind {str(kind)[:20]!r} and method {str(method)[:40]!r}"
        )
    _keys(ev, allowed, where)
    if method == "interval_bnb" and isinstance(ev.get("regions"), list):
        for k, reg in enumerate(ev["regions"]):
            if isinstance(reg, dict):  # any other shape is refused by the certificate's check
                _keys(reg, _REGION, f"{where}.regions[{k}]")
    if (kind, method) == ("sampled", "chain"):
        if ev.get("falsification") is not None:
            check_evidence(ev["falsification"], f"{where}.falsification")
        if isinstance(ev.get("interval"), dict):
            _keys(ev["interval"], _CHAIN_INTERVAL, f"{where}.interval")


def check_entry(entry: Any, where: str) -> None:
    """A problem entry and its evidence: known keys only (a sampled evidence that carries a
    counterexample's point is left to the re-check, which says what the point proves)."""
    if not isinstance(entry, dict):
        raise CertificateError(f"{where}: a problem entry is an object")
    _keys(entry, ENTRY_KEYS, where)
    ev = entry.get("evidence")
    if isinstance(ev, dict) and ev.get("kind") == "sampled" and "point" in ev:
        return
    check_evidence(ev, f"{where}.evidence")


def nominal_work(ev: dict, nodes: int) -> int:
    """The enclosure work an interval certificate states: its leaves x ``nodes`` (the operations
    of its problem's compiled expressions, :func:`.certs.work_size`) x its precision in units of
    WORK_PRECISION bits (one try per leaf)."""
    from .certs import WORK_PRECISION

    regions = ev.get("regions")
    regions = regions if isinstance(regions, list) else []  # any other shape is refused by the check
    # a complete tree of t nodes has (t + 1) / 2 leaves; an open cell ("?") costs nothing, and
    # a forged region of "?"s does not take work off the others
    leaves = sum(
        max(0, (r["tree"].count(" ") + 2) // 2 - r["tree"].count("?"))
        for r in regions
        if isinstance(r, dict) and isinstance(r.get("tree"), str)
    )
    prec = max(
        (x for x in (ev.get("precision_bits"), ev.get("endpoint_precision_bits")) if type(x) is int),
        default=0,
    )
    return leaves * nodes * max(1, -(-prec // WORK_PRECISION))
