"""The path-following claims are bound like the paper's: recheck rebuilds them from the design.

The engines are replaced by a decider that certifies only the pitch claims (the real engine)
and leaves the rest undecided, so a document is cheap to make and still carries certificates.
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.certify import UNDECIDED, Decision, decide
from rnmpc_verify.design import design_from_dict
from rnmpc_verify.documents.serial import sha256_of
from rnmpc_verify.kernel.recheck import REJECTED, VERIFIED, recheck_check_document


def _cheap(problem, budget_s=5.0, progress=None):  # noqa: ANN001, ANN202
    if problem.name.startswith("pathfollow.pitch["):
        return decide(problem, budget_s=budget_s)
    return Decision(status=UNDECIDED, method="test", evidence={"kind": "sampled", "method": "test"})


@pytest.fixture(scope="module")
def doc():
    import rnmpc_verify.certify.checklist as checklist
    from rnmpc_verify.certify.checklist import run_checklist

    # two collinear legs: the switch is trivial, so the document is quick to make
    d = (load_preset().replace("formulation.kind", "path_following")
         .replace("mission.waypoints", [[1600.0, 1300.0], [3000.0, 1300.0]])
         .replace("formulation.corridor", 35.0).replace("formulation.cruise_speed", 20.0))
    d = design_from_dict(d.raw, source="pf.toml")
    mp = pytest.MonkeyPatch()
    mp.setattr(checklist, "decide", _cheap)
    try:
        cl = run_checklist(d, fixes=False)
    finally:
        mp.undo()
    return json.loads(json.dumps(cl.to_json()))


def _pf_lines(report):  # noqa: ANN001, ANN202
    return [x for x in report.lines if x.condition.startswith("pathfollow.")]


def test_untampered_document_rechecks(doc) -> None:
    ti = _cond(doc, "pathfollow.terminal_ingredients")["readings"]["structural"]
    assert ti["verdict"] == "inconclusive"  # the cheap decider left claims open: nothing claimed
    assert any(e["status"] == "certified" for e in ti["evidence"]["problems"])
    rep = recheck_check_document(copy.deepcopy(doc))
    lines = _pf_lines(rep)
    assert lines and all(x.status == VERIFIED for x in lines), [x for x in lines if x.status != VERIFIED]
    # rebuilt from the design, not read: the for-all claims, and the closed forms (terrain, progress,
    # sensing)
    closed = ("pathfollow.terrain_clearance", "pathfollow.progress", "pathfollow.sensing")
    assert all("for-all problem" in x.rebuilt for x in lines if x.condition not in closed)
    for cid in closed:
        got = [x for x in lines if x.condition == cid]
        assert len(got) == 1 and "closed form" in got[0].rebuilt, got


def test_a_forged_progress_verdict_is_rejected(doc) -> None:
    """The design has u_min = 0 with heave: progress fails; a document saying it holds is rejected
    (recheck settles the exact floor terms itself)."""
    pr = _cond(doc, "pathfollow.progress")["readings"]["structural"]
    assert pr["verdict"] == "fails" and "u_min = 0" in pr["values"]["blocking"]
    bad = copy.deepcopy(doc)
    _cond(bad, "pathfollow.progress")["readings"]["structural"]["verdict"] = "holds"
    lines = _pf_lines(recheck_check_document(bad))
    assert any(x.status == REJECTED and x.condition == "pathfollow.progress" for x in lines)


def _cond(doc, cid):  # noqa: ANN001, ANN202
    return next(c for c in doc["conditions"] if c["id"] == cid)


def test_flipped_verdict_is_rejected(doc) -> None:
    bad = copy.deepcopy(doc)
    _cond(bad, "pathfollow.terminal_ingredients")["readings"]["structural"]["verdict"] = "holds"
    lines = _pf_lines(recheck_check_document(bad))
    assert any(x.status == REJECTED and x.condition == "pathfollow.terminal_ingredients" for x in lines)


def test_edited_terminal_set_in_the_design_is_rejected(doc) -> None:
    """Attack: a larger terminal set written into the design (its sha256 made to match)."""
    bad = copy.deepcopy(doc)
    form = bad["design_file"].setdefault("formulation", {})
    ti = _cond(bad, "pathfollow.terminal_ingredients")["readings"]["structural"]["values"]
    form.update({"gain": ti["gain"], "terminal_cost": ti["terminal_cost"],
                 "terminal_set": [[v / 2 for v in r] for r in ti["terminal_set"]]})
    bad["design_sha256"] = sha256_of(bad["design_file"])
    rep = recheck_check_document(bad)
    assert rep.exit_code == 1
    assert any(x.status == REJECTED for x in _pf_lines(rep))


def test_shrunk_box_is_rejected(doc) -> None:
    """Attack: a pitch certificate whose embedded problem has a smaller box than the claim's."""
    bad = copy.deepcopy(doc)
    ev = _cond(bad, "pathfollow.terminal_ingredients")["readings"]["structural"]["evidence"]
    entry = next(e for e in ev["problems"] if e["name"].startswith("pathfollow.pitch[")
                 and e["status"] == "certified")
    box = entry["evidence"]["problem"]["box"]
    box[0] = [box[0][0], "Rational(1, 2)"]
    rep = recheck_check_document(bad)
    line = next(x for x in _pf_lines(rep) if x.condition == "pathfollow.terminal_ingredients"
                and x.reading == "structural")
    assert line.status == REJECTED


_NESTED = """
import sympy as sp, time
from rnmpc_verify.certify import decide, ForallProblem
e, p, s = sp.symbols("e psi sigma", real=True)
b = sp.Rational(1, 11)
x, y = e / 5 + s, p + sp.Rational(3, 10)
for _ in range(5):  # the leg switch's clipped law, nested five steps
    v = sp.Rational(1, 200) * x - sp.Rational(3, 5) * y
    x, y = x - 16 * sp.sin(y), y + sp.Min(sp.Max(v, -b), b)
prob = ForallProblem(name="nested", variables=(e, p, s), box=((-20, 20), (-0.2, 0.2), (0, 1)),
                     objective=(x**2 + 3 * x * y + 100 * y**2) / 10**6 - 1,
                     constraints=(e**2 / 400 + p**2 / 0.04 - 1,), description="nested Max/Min")
t = time.time()
d = decide(prob, budget_s=4.0)
print(d.status, round(time.time() - t, 1))
"""


def test_decide_terminates_on_nested_max_min() -> None:
    """decide returns on the nested Max/Min of a clipped plan (it used to spend minutes in
    sympy's Max/Min constructors and in the SOS expansion): a termination guard, not a timing."""
    out = subprocess.run([sys.executable, "-c", _NESTED], capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-2000:]
    status = out.stdout.split()[0]
    assert status in ("certified", "refuted", "inconclusive")
