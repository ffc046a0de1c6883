"""``rnmpc-verify tolerance``: each end is a certified value and a refuted (or stated) one beyond
it, and ``recheck`` binds every end's evidence to the design with that one key changed.

The paper preset's ``remark3.tightened_sets`` (structural) holds at w_bar = 2 and fails once the
tightened sets are empty: exactly at the heave where the radius reaches the state bound, so the
upper end is refuted with the exact closed form, and the lower end is never refuted (less heave
only shrinks the radii).
"""

from __future__ import annotations

import copy
import io
import json
from pathlib import Path

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.cli import main
from rnmpc_verify.documents.tolerance import ToleranceDocument, tolerance_document
from rnmpc_verify.errors import CertificateError
from rnmpc_verify.kernel.recheck import recheck_path
from rnmpc_verify.kernel.tolerance import recheck_tolerance_document
from rnmpc_verify.tolerance import ToleranceError, candidates, param_value, tolerance

R3 = "remark3.tightened_sets"


@pytest.fixture(scope="module")
def heave() -> dict:
    t = tolerance(
        load_preset("tase2024"), ["limits.heave_max"], [R3], ("structural",), steps=12, bisections=3
    )
    return {"result": t, "doc": tolerance_document(t)}


def test_candidates_walk_outward_with_doubling_steps() -> None:
    up, down = candidates(2.0, "upper", 4), candidates(2.0, "lower", 4)
    assert up == [2.0 * 1.01, 2.0 * 1.02, 2.0 * 1.04, 2.0 * 1.08]
    assert down == [2.0 / 1.01, 2.0 / 1.02, 2.0 / 1.04, 2.0 / 1.08]
    assert candidates(-2.0, "upper", 2) == [-2.0 / 1.01, -2.0 / 1.02]  # toward 0 is up
    assert candidates(0.0, "lower", 3) == [-0.01, -0.02, -0.04]
    assert candidates(5, "lower", 4) == [4, 3, 1, -3]  # integers stay integers
    assert all(isinstance(v, int) for v in candidates(5, "upper", 5))


def test_the_upper_end_is_a_certified_value_and_a_refuted_one(heave: dict) -> None:
    t = heave["result"]
    assert t.base.outcome == "holds" and t.exit_code == 0
    (p,) = t.parameters
    lo, hi = p.ends
    assert (lo.side, hi.side) == ("lower", "upper")
    assert hi.kind == "refuted" and hi.condition == R3
    assert 2.0 <= hi.inside.value < hi.outside.value
    # the sets X_i ~ B(r_i) are empty once r_{N} = N dt w_bar passes the state bound: in between
    assert hi.inside.checklist.condition(R3).readings["structural"].verdict == "holds"
    assert hi.outside.checklist.condition(R3).readings["structural"].claim_verdict == "fails"
    # less heave only shrinks the radii: no lower end within the search
    assert lo.kind == "searched" and lo.outside is None and lo.inside.value < 2.0
    # every probe is outside exactly when it lies beyond the inside value
    for q in p.probes:
        assert (q.outcome == "holds") == (q.value <= hi.inside.value)


def test_the_document_validates_and_rechecks(heave: dict, tmp_path: Path) -> None:
    doc = heave["doc"]
    ToleranceDocument.model_validate(doc)
    f = tmp_path / "tol.json"
    f.write_text(json.dumps(doc))
    rep = recheck_path(f)
    assert rep.exit_code == 0, rep.render()
    assert [x.condition for x in rep.lines] == [
        "tolerance base",
        "tolerance limits.heave_max lower inside",
        "tolerance limits.heave_max upper inside",
        "tolerance limits.heave_max upper outside",
    ]


def _end(doc: dict, side: str) -> dict:
    return next(e for e in doc["parameters"][0]["ends"] if e["side"] == side)


def _forge(doc: dict, edit) -> int:  # noqa: ANN001
    bad = copy.deepcopy(doc)
    edit(bad)
    return recheck_tolerance_document(bad).exit_code


def test_a_moved_end_is_rejected(heave: dict) -> None:
    def move(d: dict) -> None:  # claim more room than was checked: the check is of another value
        _end(d, "upper")["inside"]["value"] = _end(d, "upper")["outside"]["value"] - 1e-3

    assert _forge(heave["doc"], move) == 1


def test_swapped_evidence_is_rejected(heave: dict) -> None:
    def swap(d: dict) -> None:  # the refuted value's check presented as the inside one
        up = _end(d, "upper")
        up["inside"]["check"], up["inside"]["value"] = up["outside"]["check"], up["outside"]["value"]

    assert _forge(heave["doc"], swap) == 1


def test_an_outcome_the_evidence_does_not_give_is_rejected(heave: dict) -> None:
    def relabel(d: dict) -> None:
        up = _end(d, "upper")
        up["outside"]["outcome"], up["kind"] = "gap", "gap"  # it is refuted, with evidence

    assert _forge(heave["doc"], relabel) == 1

    def invalid(d: dict) -> None:  # the design is valid there
        up = _end(d, "upper")
        up["outside"]["outcome"], up["kind"], up["outside"]["check"] = "invalid", "invalid", None

    assert _forge(heave["doc"], invalid) == 1


def test_a_forged_nested_claim_is_rejected(heave: dict) -> None:
    def forge(d: dict) -> None:  # the refuting claim rewritten as holding
        for c in _end(d, "upper")["outside"]["check"]["conditions"]:
            if c["id"] == R3:
                rd = c["readings"]["structural"]
                rd["verdict"] = rd["claim"] = "holds"

    assert _forge(heave["doc"], forge) == 1


def test_unordered_ends_and_a_missing_end_are_rejected(heave: dict) -> None:
    def order(d: dict) -> None:
        lo, hi = d["parameters"][0]["ends"]
        lo["side"], hi["side"] = "upper", "lower"

    assert _forge(heave["doc"], order) == 1

    def drop(d: dict) -> None:
        d["parameters"][0]["ends"].pop()

    assert _forge(heave["doc"], drop) == 1


def test_a_changed_design_or_key_is_rejected(heave: dict) -> None:
    def design(d: dict) -> None:
        d["design_file"]["limits"]["heave_max"] = 2.5

    assert _forge(heave["doc"], design) == 1

    def key(d: dict) -> None:
        d["parameters"][0]["value"] = 2.5

    assert _forge(heave["doc"], key) == 1
    bad = copy.deepcopy(heave["doc"])
    bad["targets"] = ["no.such_condition"]
    with pytest.raises(CertificateError):
        recheck_tolerance_document(bad)


def test_an_integer_key_ends_on_integers() -> None:
    # eq33.horizon (structural) bounds N above, N <= 5.072: N = 6 is refuted; below, the
    # design file's own range (N >= 1) ends the search
    t = tolerance(
        load_preset("tase2024"), ["mpc.horizon"], ["eq33.horizon"], ("structural",), steps=4, bisections=2
    )
    (p,) = t.parameters
    lo, hi = p.ends
    assert hi.kind == "refuted" and (hi.inside.value, hi.outside.value) == (5, 6)
    assert lo.kind == "invalid" and (lo.inside.value, lo.outside.value) == (1, 0)
    assert "horizon" in lo.reason and lo.outside.checklist is None
    assert all(isinstance(q.value, int) for q in p.probes)
    assert recheck_tolerance_document(tolerance_document(t)).exit_code == 0


def test_keys_and_conditions_are_checked_before_work() -> None:
    d = load_preset("tase2024")
    assert param_value(d, "limits.heave_max") == 2.0
    for key in ("limits.nothing", "mission.waypoints", "name"):
        with pytest.raises(ToleranceError):
            param_value(d, key)
    with pytest.raises(ToleranceError):
        tolerance(d, ["limits.heave_max"], ["pathfollow.iss"])  # not of the paper's formulation


def _cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    rc = main(list(args), out=out, err=err)
    return rc, out.getvalue(), err.getvalue()


def test_cli_bad_input_is_one_line_exit_2() -> None:
    for args in (
        ["--param", "limits.nothing"],
        ["--param", "mission.waypoints"],
        ["--param", "limits.heave_max", "--condition", "nope"],
        ["--param", "limits.heave_max", "--steps", "0"],
        ["--param", "limits.heave_max", "--steps", "²"],
    ):
        rc, out, err = _cli("tolerance", "tase2024", *args)
        assert rc == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, (args, err)


def test_cli_outside_value_exits_1_and_says_so() -> None:
    # theorem2 fails on the paper preset: there is no interval to give
    rc, out, _ = _cli(
        "tolerance", "tase2024", "--param", "limits.heave_max", "--condition", "eq23.terminal_level"
    )
    assert rc == 1 and "the file's values are outside" in out and "eq23.terminal_level" in out


def test_cli_text_names_the_ends(heave: dict) -> None:
    rc, out, _ = _cli(
        "tolerance", "tase2024", "--param", "limits.heave_max", "--condition", R3,
        "--reading", "structural", "--steps", "12", "--bisections", "3",
    )  # fmt: skip
    assert rc == 0
    hi = _end(heave["doc"], "upper")
    assert f"refuted at {hi['outside']['value']:.6g}: {R3} fails" in out
    assert "not proved" in out


def test_each_end_checked_on_its_own_gives_the_same_verdict(heave: dict) -> None:
    # a fresh check of the varied design (no shared decisions): certified inside, refuted beyond
    from rnmpc_verify.certify.checklist import run_checklist

    hi = heave["result"].parameters[0].ends[1]
    d = load_preset("tase2024")
    for value, verdict in ((hi.inside.value, "holds"), (hi.outside.value, "fails")):
        cl = run_checklist(
            d.replace("limits.heave_max", value), ("structural",), fixes=False, conditions=[R3]
        )
        assert cl.condition(R3).readings["structural"].verdict == verdict


@pytest.mark.slow
def test_path_following_corridor_ends_at_the_exact_room() -> None:
    # recursive feasibility needs e_bar >= e_ext + r_{N-1}: its certified margin (m of corridor)
    # puts the exact end at e_bar - margin, which must lie between the end's two values
    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_design

    d = load_design(str(Path(__file__).parents[2] / "rnmpc_verify" / "presets" / "tase2024_repaired.toml"))
    rf = "pathfollow.recursive_feasibility"
    t = tolerance(d, ["formulation.corridor"], [rf], ("structural",), steps=6, bisections=4)
    base = t.base.checklist.condition(rf).readings["structural"]
    lo, hi = t.parameters[0].ends
    exact_end = d.formulation.corridor - base.margin
    assert lo.kind == "refuted" and lo.condition == rf
    assert lo.outside.value < exact_end <= lo.inside.value
    assert hi.kind == "searched"  # a wider corridor only adds room
    assert recheck_tolerance_document(tolerance_document(t)).exit_code == 0
    own = run_checklist(d.replace("formulation.corridor", lo.outside.value), ("structural",), fixes=False,
                        conditions=[rf])  # fmt: skip
    assert own.condition(rf).readings["structural"].claim_verdict == "fails"


def test_hostile_tolerance_documents_are_refused_before_work(heave: dict, tmp_path: Path) -> None:
    # deep nesting and a wrong shape are one-line errors (exit 2), not a crash or a re-check
    deep: object = 0
    for _ in range(900):
        deep = [deep]
    bad = copy.deepcopy(heave["doc"])
    bad["parameters"][0]["probes"] = deep
    with pytest.raises(CertificateError):
        recheck_tolerance_document(bad)
    bad = copy.deepcopy(heave["doc"])
    bad["parameters"][0]["ends"][0]["kind"] = "holds everywhere"
    with pytest.raises(CertificateError):
        recheck_tolerance_document(bad)
    f = tmp_path / "t.json"
    f.write_text(json.dumps({**heave["doc"], "extra": 1}))
    rc, _, err = _cli("recheck", str(f))
    assert rc == 2 and len(err.strip().splitlines()) == 1
