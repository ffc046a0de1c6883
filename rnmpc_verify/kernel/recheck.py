"""``recheck``: a check document re-verified claim by claim, trusting nothing it states.

1. The document's shape is validated (:class:`documents.check.CheckDocument`); its design file is
   validated as a Design and must hash to ``design_sha256``.
2. For every reading and condition the claim is rebuilt from that design (:mod:`.claims`) and
   compared with the document canonically: spec, values, margin, closed-form evidence, and
   every for-all problem's name, variables, box, constraints and objective.
3. The verdict is re-derived: holds needs a checked certificate for every problem, fails a
   checked counterexample; a margin is accepted only where proved (a certificate's bound, a
   counterexample's exact value); a closed form's verdict is proved from its exact margin terms
   (:mod:`.margins`), never by a float comparison.
4. The verdict with its dependencies applied comes from the rebuilt verdicts of the conditions
   it depends on (:mod:`..theory.dependencies`), never from the document.

4. What it reads but cannot rebuild is bound or said to be unbound: an evidence object has the
   keys of its kind only (:mod:`.shape`); a problem left inconclusive whose statement the
   document's own counterexample refutes is rejected; ``design.source`` naming a preset must be
   that preset, any other source is noted as a label; fixes are the writer's advice and the
   report says "fixes: not verified".

The file is read through one guard (:mod:`rnmpc_verify.documents.files`: a regular file within
MAX_FILE_BYTES, no duplicate key, nesting bounded) and every cost is bounded before it is paid:
the enclosure work the certificates state (:class:`.certs.Work`), Gram sizes, exact sizes and
exponents (:mod:`.expr`). Limits and malformed input raise
:class:`~rnmpc_verify.errors.CertificateError` (exit 2); every other failure is a rejected line
naming the condition (exit 1).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import CertificateError, DesignError
from .certs import Verdict, Work, check_counterexample, check_interval
from .claims import Claim, RebuiltCondition, exact_margin, rebuild_cached
from .expr import LimitError, parse

__all__ = [
    "Line",
    "RecheckReport",
    "Rejected",
    "recheck_check_document",
    "recheck_path",
    "verify_evidence",
    "MAX_FILE_BYTES",
    "VERIFIED",
    "REJECTED",
    "UNVERIFIED",
]

#: a design's provenance text (never evaluated): a path, a preset, "... with key=value" edits;
#: no quotes or parentheses, so no call can be spelled in it.
_SOURCE = re.compile(r"[\w ./\\:+=,\[\]-]{1,512}\Z")
#: size of a document file.
MAX_FILE_BYTES = 32 * 2**20
VERIFIED, REJECTED, UNVERIFIED = "verified", "rejected", "unverified"


@dataclass(frozen=True)
class Line:
    """One (condition, reading): what was rebuilt and what was verified."""

    condition: str
    reading: str
    status: str
    rebuilt: str
    message: str


@dataclass(frozen=True)
class RecheckReport:
    lines: tuple[Line, ...]
    notes: tuple[str, ...] = ()

    @property
    def exit_code(self) -> int:
        """0 when every claim was bound and verified, else 1."""
        return 0 if self.lines and all(x.status == VERIFIED for x in self.lines) else 1

    def render(self) -> str:
        out = [
            f"{x.status:<10} {x.condition}[{x.reading}]: rebuilt {x.rebuilt}; {x.message}" for x in self.lines
        ]
        out += list(self.notes)
        n = sum(x.status == VERIFIED for x in self.lines)
        out.append(
            f"{n} of {len(self.lines)} claims bound and verified, "
            f"{sum(x.status == REJECTED for x in self.lines)} rejected"
        )
        return "\n".join(out) + "\n"


class Rejected(Exception):
    """A claim or proof that does not re-check (exit 1); the message says why."""

    pass


def _same(doc_value: Any, rebuilt: Any, what: str) -> None:
    from ..documents.serial import to_jsonable

    if doc_value != json.loads(json.dumps(to_jsonable(rebuilt))):
        raise Rejected(f"{what} differs from the rebuilt claim")


def recheck_path(path: str | Path) -> RecheckReport:
    """Re-check the check document (or tolerance document, :mod:`.tolerance`, box document,
    :mod:`.box`, or atlas document, :mod:`.atlas`, its rows' files beside it) in file ``path``
    (a regular file within the size limit, JSON with no duplicate key and bounded nesting:
    :mod:`rnmpc_verify.documents.files`)."""
    from ..documents.files import load_json
    from .atlas import is_atlas_document, recheck_atlas_document
    from .box import is_box_document, recheck_box_document
    from .tolerance import is_tolerance_document, recheck_tolerance_document

    doc = load_json(path, CertificateError, MAX_FILE_BYTES)
    if is_atlas_document(doc):
        return recheck_atlas_document(doc, Path(path).parent)
    if is_tolerance_document(doc):
        return recheck_tolerance_document(doc)
    if is_box_document(doc):
        return recheck_box_document(doc)
    return recheck_check_document(doc)


def _validate(doc: Any) -> Any:

    from ..documents.check import CheckDocument
    from ..documents.files import MAX_JSON_DEPTH, json_depth

    if not isinstance(doc, dict):
        raise CertificateError("a check document is a JSON object")
    if json_depth(doc) > MAX_JSON_DEPTH:
        raise LimitError(f"the document is nested deeper than {MAX_JSON_DEPTH}")
    if "conditions" not in doc or "schema_version" not in doc:
        raise CertificateError(
            "not a check document (rnmpc-verify check --format json); an "
            "evidence document alone states its own claim, nothing binds it"
        )
    from ..documents.check import SCHEMA_VERSION

    version = doc["schema_version"]
    if isinstance(version, str) and version != SCHEMA_VERSION:  # another toolkit's: say what to do
        raise CertificateError(
            f"schema_version {repr(version)[:20]}: this rnmpc-verify re-checks check "
            f"documents of schema {SCHEMA_VERSION}; run `rnmpc-verify check --format json` again to write one"
        )
    return validated(CheckDocument, doc)


def validated(model: Any, doc: Any) -> Any:
    """``doc`` as the pydantic ``model``; its first error as one CertificateError line (exit 2)."""
    from pydantic import ValidationError

    try:
        return model.model_validate(doc)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(x) for x in err["loc"])
        raise CertificateError(f"{loc}: {err['msg']}") from None


def recheck_check_document(doc: Any, scope: frozenset[str] | None = None) -> RecheckReport:
    """Re-check a check document (a parsed JSON object); see the module docstring. ``scope``:
    the document must hold exactly these conditions of the registry (a set closed under
    ``depends_on``: a tolerance document's checks), not every one."""
    from .. import __version__
    from ..design import design_from_dict
    from ..documents.serial import sha256_of
    from ..settings import READINGS

    model = _validate(doc)
    _prescan(doc)
    notes = []
    if model.toolkit_version != __version__:
        notes.append(
            f"written by version {model.toolkit_version}, re-checked by {__version__}: "
            "accepted only where its claims rebuild identically"
        )
    try:
        source = doc["design"].get("source")
        if not (isinstance(source, str) and _SOURCE.match(source)):
            raise CertificateError(
                "design.source: a preset name or a file path of at most 512 "
                "letters, digits, spaces and . / \\ : _ - + = , [ ] characters"
            )
        design = design_from_dict(doc["design_file"], source=source)
    except DesignError as exc:
        raise CertificateError(f"design_file: {exc}") from None
    readings = doc["readings"]
    if not readings or len(set(readings)) != len(readings) or not set(readings) <= set(READINGS):
        raise CertificateError(f"readings: a non-empty list of distinct readings of {READINGS}")
    if sha256_of(doc["design_file"]) != doc["design_sha256"]:
        bad = _rejected("design", "the design's sha256", "design_sha256 is not the hash of design_file")
        return RecheckReport((bad,), tuple(notes))
    lines: list[Line] = []
    try:
        _same(doc["design"], design.to_dict(), "design")
    except Rejected as exc:
        lines.append(_rejected("design", "the design's normalised form", str(exc)))
    source_line, source_note = _check_source(source, doc["design_sha256"])
    lines += [source_line] if source_line else []
    notes += [source_note] if source_note else []
    memo: dict = {}
    rebuilt = {
        r: {c.id: c for c in rebuild_cached(design, doc["design_sha256"], r, memo, scope)} for r in readings
    }
    ids = list(dict.fromkeys(cid for r in readings for cid in rebuilt[r]))
    got = [c["id"] for c in doc["conditions"]]
    if got != ids:
        missing = sorted(set(ids) - set(got)) or sorted(set(got) - set(ids)) or ["order"]
        why = f"the document's conditions are not the registry's ({missing[0]})"
        lines.append(_rejected("conditions", f"{len(ids)} conditions", why))
        return RecheckReport(tuple(lines), tuple(notes))
    _check_terminal(doc, design, rebuilt, lines)
    session, opened = _Session(), []
    own: dict[tuple[str, str], str | None] = {}  # each claim's verdict as rebuilt here
    at: dict[tuple[str, str], int] = {}
    for k, cdoc in enumerate(doc["conditions"]):
        mine = [r for r in readings if cdoc["id"] in rebuilt[r]]
        if sorted(cdoc["readings"]) != sorted(mine):
            lines.append(_rejected(cdoc["id"], "readings", "the condition's readings are not the registry's"))
            continue
        for r in mine:
            line, own[cdoc["id"], r], open_ = _one(
                design, rebuilt[r][cdoc["id"]], r, cdoc, cdoc["readings"][r], f"conditions[{k}]", session
            )
            opened.append((len(lines), open_))
            at[cdoc["id"], r] = len(lines)
            lines.append(line)
        conds = [rebuilt[r][cdoc["id"]] for r in mine]
        flags = [c.cond.no_design_can(c.ctx) for c in conds]
        held = any(cdoc["readings"][r]["verdict"] == "holds" for r in mine)
        try:
            _same(
                cdoc.get("no_design_can"),
                flags[0] if flags and all(flags) and not held else None,
                "no_design_can",
            )
        except Rejected as exc:
            lines.append(_rejected(cdoc["id"], "no_design_can", str(exc)))
    _refuted_elsewhere(lines, opened, session)
    own.update({key: None for key, i in at.items() if lines[i].status == REJECTED})
    _check_dependencies(doc, rebuilt, own, at, lines)
    return RecheckReport(tuple(lines), tuple(notes + _fix_notes(doc)))


def _check_source(source: str, sha: str) -> tuple[Line | None, str | None]:
    """design.source against the design: a preset's name is checked (the design file must be
    that preset's); any other text is the writer's label, said so."""
    from ..design import PRESETS, load_preset
    from ..documents.serial import sha256_of

    name = source.removeprefix("preset:") if source.startswith("preset:") else None
    if name is not None and name in PRESETS:
        if sha256_of(load_preset(name).raw) != sha:
            why = f"design.source says preset {name!r}, but design_file is not that preset"
            return _rejected("design", "design.source", why), None
        return None, None
    return None, (
        f"design.source {source[:80]!r}: the writer's label, not verified "
        "(the design itself is bound by design_sha256)"
    )


def _fix_notes(doc: dict) -> list[str]:
    """Fixes are the writer's advice (``fix_status``): none is rebuilt, so none is verified."""
    n = sum(len(rd["fix"]) for c in doc["conditions"] for rd in c["readings"].values())
    if not n:
        return []
    return [f"fixes: not verified ({n} offered as advice; recheck rebuilds no fix: read them as suggestions)"]


def _check_dependencies(
    doc: dict,
    rebuilt: dict[str, dict],
    own: dict[tuple[str, str], str | None],
    at: dict[tuple[str, str], int],
    lines: list[Line],
) -> None:
    """Each reading's verdict and ``rests_on`` from the rebuilt claims' verdicts by the
    dependency rule (:func:`..theory.dependencies.settle`), never from the document: a "holds"
    over a premise that does not hold is rejected. A claim that did not re-check leaves its
    dependents' verdicts unverified."""
    from ..theory.dependencies import settle

    specs = {c.id: c.cond for r in rebuilt for c in rebuilt[r].values()}.values()
    known = {key: v for key, v in own.items() if v is not None}
    settled = settle(specs, known)
    by_id = {c["id"]: c for c in doc["conditions"]}
    for key, i in at.items():
        cid, r = key
        rdoc = by_id[cid]["readings"][r]
        line = lines[i]
        if key not in settled:
            continue  # its own line is already rejected
        verdict, rests = settled[key]
        unbuilt = [d for d in rebuilt[r][cid].cond.depends_on if (d, r) in own and own[d, r] is None]
        if unbuilt and line.status != REJECTED:
            why = f"{line.message}; its verdict is not settled: it rests on {unbuilt[0]}, not re-checked"
            lines[i] = Line(cid, r, UNVERIFIED, line.rebuilt, why)
            continue
        try:
            _same(rdoc.get("verdict"), verdict, "verdict (its dependencies applied)")
            _same(rdoc.get("rests_on"), list(rests), "rests_on")
        except Rejected as exc:
            if line.status != REJECTED:
                lines[i] = Line(cid, r, REJECTED, line.rebuilt, f"{exc}: the rebuilt verdict is {verdict}")
            continue
        if verdict != rdoc.get("claim") and line.status != REJECTED:
            lines[i] = Line(cid, r, line.status, line.rebuilt, f"{line.message}; {verdict}: {_rests(rests)}")


def _rests(rests: Any) -> str:
    return "rests on " + ", ".join(f"{x['condition']} ({x['verdict']})" for x in rests)


#: the keys of a for-all reading's evidence (``certify.aggregate``: the kind and the problems, a
#: note where no problem could be stated, the raised room of a tightened margin)
FORALL_EVIDENCE_KEYS = frozenset({"kind", "problems", "note", "tightening"})


def _prescan(doc: dict) -> None:
    """Every embedded expression and point through the grammar's limits, every evidence object
    through its known keys (:mod:`.shape`), and the work its certificates state through the
    work limit, before any rebuilding: a size bomb is refused (exit 2) at the cost of reading it."""
    from .certs import MAX_WORK, work_size
    from .expr import parse_rational
    from .shape import check_entry, nominal_work
    from .sos_check import gram_work

    work = 0
    for k, c in enumerate(doc["conditions"]):
        for r, rd in c["readings"].items():
            ev = rd["evidence"]
            holder = ev.get("engines") if ev.get("kind") == "closed_form" else None
            if isinstance(holder, dict) and set(holder) - {"kind", "problems"}:
                raise CertificateError(f"conditions[{k}].readings.{r}.evidence.engines: unknown keys")
            # a for-all reading's evidence is the aggregate's: anything else would ride through
            # the re-check unread and reach the reports
            if isinstance(ev, dict) and ev.get("kind") != "closed_form" and set(ev) - FORALL_EVIDENCE_KEYS:
                raise CertificateError(f"conditions[{k}].readings.{r}.evidence: unknown keys")
            entries = _entries(rd["evidence"])
            for i, e in enumerate(entries if isinstance(entries, list) else []):
                w = f"conditions[{k}].readings.{r}.evidence.problems[{i}]"
                check_entry(e, w)
                sub, w = e["evidence"], f"{w}.evidence"
                if "problem" in sub:
                    _check_problem_text(sub["problem"], f"{w}.problem")
                    if sub.get("method") == "interval_bnb":
                        p = sub["problem"]
                        nodes = sum(work_size(parse(t)) for t in [p["objective"], *p["constraints"]])
                        work += nominal_work(sub, nodes)
                    elif sub.get("method") == "sos":
                        gram_work(sub, w)
                pt = sub.get("point")
                if isinstance(pt, dict):
                    for v, x in pt.items():
                        parse_rational(x, f"{w}.point.{str(v)[:40]}")
    if work > MAX_WORK:
        raise LimitError(
            f"the interval certificates state {work} units of enclosure work (leaves x operations "
            f"of the compiled expressions x precision), over the limit of {MAX_WORK}"
        )


def _entries(ev: dict) -> Any:
    """The problem entries of a reading's evidence (a closed form's under its engines)."""
    holder = ev.get("engines") if ev.get("kind") == "closed_form" else ev
    return holder.get("problems") if isinstance(holder, dict) else None


def bound_design(doc: dict, declared_sha256: str, source: str) -> Any:
    """The design a box or tolerance document is about (its ``design_file``, validated: a bad one
    is a malformed document), or the report that rejects it where ``declared_sha256`` is not the
    file's hash."""
    from ..design import design_from_dict
    from ..documents.serial import sha256_of

    try:
        design = design_from_dict(doc["design_file"], source=source)
    except DesignError as exc:
        raise CertificateError(f"design_file: {exc}") from None
    if sha256_of(doc["design_file"]) != declared_sha256:
        return RecheckReport(
            (_rejected("design", "the design's sha256", "design_sha256 is not the hash of design_file"),)
        )
    return design


def _rejected(what: str, rebuilt: str, why: str) -> Line:
    return Line(what, "-", REJECTED, rebuilt, why)


def _check_terminal(doc: dict, design: Any, rebuilt: dict[str, dict], lines: list[Line]) -> None:
    """eps, eps_f of each reading, as the context its claims were rebuilt in states them
    (computed once there); a reading with no rebuilt condition gets a context of its own."""
    from ..theory.condition import ReadingContext

    for r, conds in rebuilt.items():
        ctx = next((c.ctx for c in conds.values()), None) or ReadingContext(design, r)
        try:
            _same(doc["terminal_parameters"].get(r), ctx.terminal_json(), "terminal_parameters")
        except Rejected as exc:
            lines.append(Line("terminal_parameters", r, REJECTED, "eps, eps_f (23)", str(exc)))


@dataclass
class _Session:
    """What one document's re-check shares between its claims: the enclosure work left, and
    the statements its own counterexamples refute (statement -> the refuted problem's name)."""

    work: Work = field(default_factory=Work)
    refuted: dict[str, str] = field(default_factory=dict)


def _statement(claim: Claim) -> str:
    """A problem's statement, its names left out (the readings state many problems twice)."""
    return json.dumps(
        {k: v for k, v in claim.json.items() if k not in ("name", "description")}, sort_keys=True
    )


def _one(
    design: Any, rc: RebuiltCondition, reading: str, cdoc: dict, rdoc: dict, where: str, session: _Session
) -> tuple[Line, str | None, list[tuple[str, str]]]:
    """The line of one claim, its own verdict as rebuilt (None: it did not re-check), and the
    (statement, name) of each of its problems it leaves open."""
    what = "closed form" if rc.closed is not None else f"{len(rc.claims)} for-all problem(s)"
    open_: list[tuple[str, str]] = []
    try:
        for key, value in rc.spec.items():
            _same(cdoc[key], value, key)
        if rc.closed is not None:
            _same_result(rdoc, rc.closed, rc.cond)
            status, msg = _settle_closed(rc.closed.verdict, rc)
            verdict = rc.closed.verdict
        else:
            status, msg, verdict, open_ = _forall(
                design, rc, reading, rdoc, f"{where}.readings.{reading}", session
            )
    except Rejected as exc:
        return Line(rc.id, reading, REJECTED, what, str(exc)), None, []
    return Line(rc.id, reading, status, what, msg), verdict, open_


def _refuted_elsewhere(lines: list[Line], opened: list[tuple[int, list]], session: _Session) -> None:
    """A problem the document leaves open although its own counterexample (under another
    reading or name) refutes the same statement: the claim that holds is "fails", so the
    line is rejected, never verified (an honest document decides such a twin once)."""
    for i, keys in opened:
        hit = next(((name, session.refuted[k]) for k, name in keys if k in session.refuted), None)
        if hit is not None and lines[i].status != REJECTED:
            x = lines[i]
            why = (
                f"problem {hit[0]!r} is left inconclusive, but the document's own counterexample "
                f"to {hit[1]!r} refutes the same statement: the claim fails"
            )
            lines[i] = Line(x.condition, x.reading, REJECTED, x.rebuilt, why)


def _same_result(rdoc: dict, res: Any, cond: Any) -> None:
    """The document's reading against the rebuilt own claim (the verdict with its dependencies
    applied is :func:`_check_dependencies`')."""
    for key, value in (
        ("claim", res.verdict),
        ("values", res.values),
        ("margin", res.margin),
        ("margin_found", res.margin_found),
        ("margin_unit", res.margin_unit),
        ("margin_quantity", res.margin_quantity),
        ("margin_relative_to", res.margin_relative_to),
        ("evidence", res.evidence),
        ("derivation", res.latex()),
        ("summary", cond.summary(res)),
    ):
        _same(rdoc.get(key), value, key)


def _settle_closed(verdict: str, rc: RebuiltCondition) -> tuple[str, str]:
    """The rebuilt verdict against what the exact margin terms prove (:mod:`.margins`):
    inconclusive claims nothing; holds or fails needs the terms to prove it."""
    from .margins import settle

    if verdict == "inconclusive":
        return VERIFIED, "inconclusive: nothing is claimed"
    terms = exact_margin(rc)
    if terms is None:
        return UNVERIFIED, f"{verdict}: no exact margin is derived for this closed form: not settled"
    proved, how = settle(terms)
    if proved is None:
        return UNVERIFIED, f"{verdict}: {how}: not settled"
    if proved != verdict:
        raise Rejected(f"verdict {verdict}, but exactly it {proved}: {how}")
    return VERIFIED, f"{verdict}: {how}"


def _check_problem_text(p: Any, where: str) -> None:
    """Every expression of an embedded problem through the grammar and its limits."""
    if not isinstance(p, dict):
        raise CertificateError(f"{where}: a problem is an object")
    for k in ("variables", "constraints"):
        if not isinstance(p.get(k), list) or len(p[k]) > 64:
            raise LimitError(f"{where}.{k}: a list of at most 64 expressions")
        for i, t in enumerate(p[k]):
            parse(t, f"{where}.{k}[{i}]")
    parse(p.get("objective"), f"{where}.objective")
    box = p.get("box")
    if not isinstance(box, list) or len(box) > 64:
        raise LimitError(f"{where}.box: a list of at most 64 intervals")
    for i, iv in enumerate(box):
        if not isinstance(iv, list) or len(iv) != 2:
            raise CertificateError(f"{where}.box[{i}]: an interval is [lo, hi]")
        parse(iv[0], f"{where}.box[{i}]")
        parse(iv[1], f"{where}.box[{i}]")


def verify_evidence(
    ev: Any, claim: Claim, where: str, need: float = -math.inf, work: Work | None = None
) -> tuple[str, Verdict | None]:
    """(status the evidence proves, the check's verdict); Rejected when it does not check.
    ``need``: the sup bound a certificate must prove (its leaves are not tightened below it);
    ``work``: the enclosure work it may spend (a document shares one budget)."""
    from .sos_check import recheck_sos

    if not isinstance(ev, dict) or ev.get("kind") not in ("certificate", "counterexample", "sampled"):
        raise CertificateError(f"{where}: evidence kind must be certificate, counterexample or sampled")
    if ev["kind"] == "sampled":
        if "point" in ev:  # a counterexample relabelled "sampled": what does its point prove?
            _check_problem_text(ev.get("problem"), f"{where}.problem")
            same = {k: v for k, v in ev["problem"].items() if k not in ("name", "description")} == {
                k: v for k, v in claim.json.items() if k not in ("name", "description")
            }
            if same and check_counterexample(ev, claim, where).ok:
                raise Rejected(
                    f"problem {claim.name!r} is left inconclusive, but its own evidence's point "
                    "is a counterexample: the claim fails"
                )
            from .shape import check_evidence

            check_evidence(ev, where)  # unknown keys: refused
        return "inconclusive", None
    if "problem" not in ev:
        raise CertificateError(f"{where}: a {ev['kind']} carries its problem")
    _check_problem_text(ev["problem"], f"{where}.problem")
    # name and description are the entry's (compared there): an identical statement of the
    # other reading is decided once and embedded under its first name
    if {k: v for k, v in ev["problem"].items() if k not in ("name", "description")} != {
        k: v for k, v in claim.json.items() if k not in ("name", "description")
    }:
        raise Rejected(f"problem {claim.name!r}: the embedded problem is not the rebuilt claim")
    if ev["kind"] == "counterexample":
        v = check_counterexample(ev, claim, where)
        status = "refuted"
    elif ev.get("method") == "interval_bnb":
        v = check_interval(ev, claim, where, need, work)
        status = "certified"
    elif ev.get("method") == "sos":
        ok, msg = recheck_sos(ev, claim.problem, where)
        v, status = Verdict(ok, msg, sup_bound=0.0), "certified"
    else:
        raise CertificateError(f"{where}.method: no checker for {str(ev.get('method'))[:40]!r}")
    if not v.ok:
        raise Rejected(f"problem {claim.name!r}: {v.message}")
    return status, v


#: a counterexample's float value (max_found, lhs_float) is its exact value rounded; the
#: engine's enclosure may differ from the kernel's by a few ulps (relative), allowed below
#: (and above for lhs_float, which is rounded to nearest).
VALUE_REL_TOL = 1e-12


def _number(x: Any) -> float | None:
    """x as a float when it is a JSON number a float holds (not NaN, not a bool), else None."""
    if not isinstance(x, (int, float)) or isinstance(x, bool):
        return None
    try:
        f = float(x)
    except OverflowError:
        return None
    return None if math.isnan(f) else f


def _near(x: Any, lo: Any, hi: Any, above: bool = True) -> bool:
    """x within [lo, hi] to a relative VALUE_REL_TOL (below only, where ``above`` is False:
    then x may not exceed the enclosure's upward-rounded top)."""
    from .arith import float_down, float_up

    x = _number(x)
    if x is None or not math.isfinite(x):
        return False
    a, b = float_down(lo), float_up(hi)
    slack = VALUE_REL_TOL * max(abs(a), abs(b))
    return a - slack <= x <= (b + slack if above else b)


def _forall(
    design: Any, rc: RebuiltCondition, reading: str, rdoc: dict, where: str, session: _Session
) -> tuple[str, str, str, list[tuple[str, str]]]:
    ev = rdoc["evidence"]
    closed = ev.get("kind") == "closed_form"
    entries = _entries(ev)
    if not isinstance(entries, list) or len(entries) != len(rc.claims):
        raise Rejected(
            f"the evidence lists {len(entries) if isinstance(entries, list) else 'no'} "
            f"problems; the claim has {len(rc.claims)}"
        )
    statuses, sups, founds = [], [], []
    for i, (entry, claim) in enumerate(zip(entries, rc.claims, strict=False)):
        w = f"{where}.evidence.problems[{i}]"
        if not isinstance(entry, dict):
            raise CertificateError(f"{w}: an object")
        if entry.get("name") != claim.name or entry.get("description") != claim.problem.description:
            raise Rejected(
                f"problem {i} is named {str(entry.get('name'))[:80]!r}; the rebuilt claim is {claim.name!r}"
            )
        sb = entry.get("sup_bound")
        sb = -math.inf if sb == "-inf" else _number(sb)  # "-inf": every leaf lies outside S
        status, v = verify_evidence(
            entry.get("evidence"), claim, f"{w}.evidence", -math.inf if sb is None else sb, session.work
        )
        if entry.get("status") != status:
            raise Rejected(
                f"problem {claim.name!r} says {str(entry.get('status'))[:20]!r}; its evidence proves {status}"
            )
        if status == "certified":
            if v is None or v.sup_bound is None:
                raise Rejected(f"problem {claim.name!r}: the certificate proves no bound")
            if sb is None or sb < v.sup_bound:
                raise Rejected(
                    f"problem {claim.name!r}: sup_bound {str(entry.get('sup_bound'))[:40]} is not a "
                    f"number >= the proved bound {v.sup_bound!r}"
                )
            sups.append(sb)
        elif status == "refuted":
            if v is None or v.lhs is None:
                raise Rejected(f"problem {claim.name!r}: the counterexample proves no value")
            mf = entry.get("max_found")
            # the violation reported is the counterexample's own, proved value: never above
            # its enclosure (a float seen elsewhere in a search proves nothing)
            if not (isinstance(mf, (int, float)) and _near(mf, *v.lhs, above=False)):
                raise Rejected(
                    f"problem {claim.name!r}: max_found {str(mf)[:40]} is not the counterexample's value"
                )
            if not _near(entry["evidence"].get("lhs_float"), *v.lhs):
                raise Rejected(f"problem {claim.name!r}: lhs_float is not the counterexample's value")
            founds.append(float(mf))
            session.refuted.setdefault(_statement(claim), claim.name)
        statuses.append(status)
    margin: float | None
    if "refuted" in statuses:
        verdict, margin = "fails", -max(founds)
    elif statuses and all(s == "certified" for s in statuses):
        verdict, margin = "holds", -max(sups) if sups else None
    else:
        verdict, margin = "inconclusive", None
    kinds = {"fails": "counterexample", "holds": "certificate", "inconclusive": "sampled"}
    counts = {
        "problems": len(rc.claims),
        "refuted": statuses.count("refuted"),
        "certified": statuses.count("certified"),
    }
    engines = ev.get("engines") if closed else ev
    if not isinstance(engines, dict) or engines.get("kind") != kinds[verdict]:
        raise Rejected(f"evidence kind {str(ev.get('kind'))[:20]!r}; the problems prove {verdict}")
    res = rc.cond.decided(rc.ctx, verdict, margin, engines, counts)
    _same_result(rdoc, res, rc.cond)
    n = {s: statuses.count(s) for s in set(statuses)}
    how = (
        ", ".join(f"{k} {v}" for k, v in sorted(n.items()))
        + " (every certificate and counterexample re-checked)"
    )
    open_ = [(_statement(c), c.name) for c, s in zip(rc.claims, statuses, strict=True) if s == "inconclusive"]
    if res.evidence.get("kind") == "closed_form":  # a closed form settled what the engines left
        status, msg = _settle_closed(res.verdict, rc)
        return status, f"{msg}; engines: {how}", res.verdict, open_
    return VERIFIED, f"{verdict}: {how}", res.verdict, open_
