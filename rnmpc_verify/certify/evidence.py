"""Evidence documents that outlive the run, and their re-check without the producing solver.

An evidence document is a JSON object ``{"kind", "method", "problem", ...data}``:

=================  ===================  ====================================================
kind               method               data re-checked
=================  ===================  ====================================================
certificate        interval_bnb         bisection leaves (exact rational boxes), each settled
                                        by an arb enclosure; coverage of the box (or of the
                                        faces of a homogeneous reduction) is re-derived
certificate        sos                  rational Gram matrices and multipliers: the polynomial
                                        identity and positive semidefiniteness, exactly
counterexample     any                  the exact rational point: inside the box, every
                                        constraint <= 0, objective > 0 (exact or certain arb)
sampled            any                  nothing to re-check (sampling proves nothing)
=================  ===================  ====================================================

:func:`recheck_document` takes one document; :func:`recheck_tree` walks any JSON value (a whole
``check --format json`` output included) and re-checks every evidence document inside it.
Only sympy and python-flint are used: no optimiser, no SDP solver.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterator

from ..errors import CertificateError
from ._expr import parse_frac, problem_from_json

__all__ = ["RecheckResult", "recheck_document", "recheck_tree", "recheck_file", "iter_evidence",
           "VERIFIED", "FAILED", "SKIPPED"]

VERIFIED, FAILED, SKIPPED = "verified", "failed", "skipped"
_KINDS = ("certificate", "counterexample", "sampled")


@dataclass(frozen=True)
class RecheckResult:
    """Outcome of re-checking one evidence document; ``where`` is its JSON path in the file."""

    status: str  # verified | failed | skipped
    kind: str
    method: str
    problem: str
    message: str
    where: str = ""

    @property
    def ok(self) -> bool:
        return self.status != FAILED


def recheck_document(doc: dict[str, Any], where: str = "") -> RecheckResult:
    """Re-verify one evidence document. Raises CertificateError when it is malformed."""
    if not isinstance(doc, dict):
        raise CertificateError(f"{where or 'document'}: evidence must be a JSON object")
    kind = doc.get("kind")
    method = str(doc.get("method", ""))
    if kind not in _KINDS:
        raise CertificateError(f"{where or 'document'}: kind {kind!r} is not one of {_KINDS}")
    if kind == "sampled":
        return RecheckResult(SKIPPED, kind, method, _name(doc), "sampling evidence proves nothing; "
                             "nothing to re-check", where)
    if "problem" not in doc:
        raise CertificateError(f"{where or 'document'}: a {kind} must carry its problem")
    problem = problem_from_json(doc["problem"])
    if kind == "counterexample":
        ok, msg = _recheck_counterexample(doc, problem)
    elif method == "interval_bnb":
        from .interval import recheck_certificate

        ok, msg = recheck_certificate(doc, problem)
    elif method == "sos":
        from .sos import recheck_sos

        ok, msg = recheck_sos(doc, problem)
    else:
        raise CertificateError(f"{where or 'document'}: no re-checker for certificate method {method!r}")
    return RecheckResult(VERIFIED if ok else FAILED, kind, method, problem.name, msg, where)


def _name(doc: dict[str, Any]) -> str:
    p = doc.get("problem")
    return str(p.get("name", "")) if isinstance(p, dict) else ""


def _recheck_counterexample(doc: dict[str, Any], problem: Any) -> tuple[bool, str]:
    from .interval import counterexample_evidence

    pt_doc = doc.get("point")
    names = [str(v) for v in problem.variables]
    if not isinstance(pt_doc, dict) or set(pt_doc) != set(names):
        raise CertificateError(f"counterexample point must give every variable {names} exactly")
    point: list[Fraction] = [parse_frac(pt_doc[n]) for n in names]
    ev = counterexample_evidence(problem, point, str(doc.get("method", "")))
    if ev is None:
        return False, "the point is not certainly in the set with a certain violation"
    return True, f"{ev['inequality']} is violated: lhs = {ev['lhs']} > 0 at {ev['point']}"


def iter_evidence(obj: Any, where: str = "$") -> Iterator[tuple[str, dict[str, Any]]]:
    """Every evidence document inside a JSON value (an object with a known ``kind`` and a method)."""
    if isinstance(obj, dict):
        if obj.get("kind") in _KINDS and "method" in obj:
            yield where, obj
            return
        for k, v in obj.items():
            yield from iter_evidence(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from iter_evidence(v, f"{where}[{i}]")


def recheck_tree(obj: Any) -> list[RecheckResult]:
    """Re-check every evidence document in ``obj``; CertificateError when there is none."""
    found = list(iter_evidence(obj))
    if not found:
        raise CertificateError("no evidence document found (expected an object with kind "
                               "certificate | counterexample | sampled, or a check --format json output)")
    return [recheck_document(doc, where) for where, doc in found]


def recheck_file(path: str | Path) -> list[RecheckResult]:
    """Re-check an evidence file: one document, a list of them, or a whole check JSON output."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise CertificateError(f"cannot read evidence file {p}: {exc.strerror}") from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CertificateError(f"{p} is not JSON: {exc.msg} at line {exc.lineno}; "
                               "pass a file written by check --format json or by the certify API") from exc
    return recheck_tree(data)
