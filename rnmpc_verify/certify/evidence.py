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
``check --format json`` output included) and re-checks every evidence document inside it;
:func:`check_proofs_file` reads a file for it. The checks are the kernel's
(:mod:`rnmpc_verify.kernel`): no optimiser, no SDP solver, no eval.

These are proof-only checks: each proof is checked against the problem it states itself, and
nothing binds that problem to a condition of a design, so a result here says that a proof is
valid, never that a verdict is. The bound re-check of a check document, claim by claim, is
``rnmpc_verify.recheck_file`` (:func:`rnmpc_verify.kernel.recheck_path`, ``rnmpc-verify recheck``).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import CertificateError
from ._expr import problem_from_json

__all__ = [
    "RecheckResult",
    "recheck_document",
    "recheck_tree",
    "check_proofs_file",
    "iter_evidence",
    "VERIFIED",
    "FAILED",
    "SKIPPED",
]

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
    """Re-verify one evidence document against the problem it states itself, with the kernel.

    Nothing binds that problem to a condition: this checks a proof, not a claim (``rnmpc-verify
    recheck`` binds claims). Raises CertificateError when the document is malformed."""
    from ..kernel.claims import Claim
    from ..kernel.recheck import Rejected, verify_evidence

    w = where or "document"
    if not isinstance(doc, dict):
        raise CertificateError(f"{w}: evidence must be a JSON object")
    kind = doc.get("kind")
    method = str(doc.get("method", ""))
    if kind not in _KINDS:
        raise CertificateError(f"{w}: kind {kind!r} is not one of {_KINDS}")
    if kind == "sampled":
        return RecheckResult(
            SKIPPED, kind, method, _name(doc), "sampling evidence proves nothing; nothing to re-check", where
        )
    if "problem" not in doc:
        raise CertificateError(f"{w}: a {kind} must carry its problem")
    claim = Claim.stated(doc["problem"], problem_from_json(doc["problem"]))
    try:
        _, v = verify_evidence(doc, claim, w)
    except Rejected as exc:
        return RecheckResult(FAILED, kind, method, claim.name, str(exc), where)
    return RecheckResult(VERIFIED, kind, method, claim.name, v.message if v else "", where)


def _name(doc: dict[str, Any]) -> str:
    p = doc.get("problem")
    return str(p.get("name", "")) if isinstance(p, dict) else ""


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
        raise CertificateError(
            "no evidence document found (expected an object with kind "
            "certificate | counterexample | sampled, or a check --format json output)"
        )
    return [recheck_document(doc, where) for where, doc in found]


def check_proofs_file(path: str | Path) -> list[RecheckResult]:
    """Check every proof in an evidence file (one document, a list of them, or a whole check
    JSON output) against the problem it states itself. Proof-only: it binds no proof to a
    condition and so counts no verdict (``rnmpc_verify.recheck_file`` does)."""
    from ..documents.files import load_json

    return recheck_tree(load_json(path, CertificateError))
