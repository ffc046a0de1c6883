"""Terminal tables that fit: every cell wraps instead of being cut, numbers are decimals, fixes
say what they do and what they break."""

from __future__ import annotations

import json
import re

import pytest

from rnmpc_verify.report.console import render_check
from rnmpc_verify.report.tables import design_rows, fix_breaks, fix_text, fmt, is_fix, render, rich_table

RATIONAL = re.compile(r"\d{6,}/\d{6,}")


def _cells(text: str, n_cols: int) -> list[list[str]]:
    """The cells of a rendered rich table (box SQUARE with row lines), each column's pieces of
    one row joined: what a reader can piece together from the wrapped lines."""
    rows: list[list[str]] = []
    current: list[str] | None = None
    for line in text.splitlines():
        if line.startswith(("┌", "└", "├")):
            if current is not None:
                rows.append(current)
            current = [""] * n_cols
            continue
        if line.startswith("│") and current is not None:
            parts = line.split("│")[1:-1]
            assert len(parts) == n_cols, line
            for i, p in enumerate(parts):
                current[i] += p.strip() + " "
    return [[" ".join(c.split()) for c in r] for r in rows]


def _tables(text: str) -> list[list[list[str]]]:
    """Every rich table in ``text``, as :func:`_cells`."""
    out, block = [], None
    for line in text.splitlines():
        if line.startswith("┌"):
            block = [line]
        elif block is not None:
            block.append(line)
            if line.startswith("└"):
                n = block[1].count("│") - 1
                out.append(_cells("\n".join(block), n))
                block = None
    return out


def _squash(s: str) -> str:
    return "".join(s.split())


@pytest.mark.parametrize("width", [80, 120])
def test_rich_table_wraps_and_loses_nothing(width: int) -> None:
    rows = [
        [
            "theorem2.recursive_feasibility",
            "Theorem 1, (22), (23)",
            "no value of this parameter can: none in [v/2^30, v*2^30] makes it hold (searched on a "
            "geometric grid) (large values: margin tends to -19.98)",
        ],
        ["x" * 70, "short", "a_very_long_identifier_without_spaces_" * 3],
    ]
    text = render(rich_table(["id", "eq.", "why"], rows, lines=True), width=width)
    assert max(map(len, text.splitlines())) <= width
    got = _cells(text, 3)
    assert got[0] == ["id", "eq.", "why"]
    for want, have in zip(rows, got[1:], strict=True):
        assert [_squash(c) for c in have] == [_squash(c) for c in want]


def _check_doc() -> dict:
    """A check document with long text, raw rationals and both forms of fixes."""
    long_reason = (
        "no value of this parameter can: the e_z^2 coefficient of (20) is Q[1][1] > 0 "
        "whatever k1, k2, dt, P, R, eps (e_z enters the nominal error update only additively)"
    )
    cond = lambda cid, verdict, margin, fix, **kw: {  # noqa: E731
        "id": cid,
        "title": cid,
        "equation": "Theorem 1, (22), (23)",
        "statement": "",
        "depends_on": [],
        "readings": {
            r: {
                "verdict": verdict,
                "claim": verdict,
                "rests_on": [],
                "values": {},
                "margin": margin,
                "margin_found": margin,  # closed forms: exact
                "fix": fix,
                "evidence": {
                    "kind": "closed_form",
                    "lhs": "-8575860843164467/140737488355328 + pi/6",
                    "rhs": 0.5,
                },
                **kw,
            }
            for r in ("literal", "structural")
        },
    }
    return {
        "design": {"name": "d", "source": "test", "mpc": {"Q": [0.06, 0.06, 0.06], "dt": 1.0}},
        "readings": ["literal", "structural"],
        "terminal_parameters": {},
        "conditions": [
            cond(
                "theorem1.terminal_invariance",
                "fails",
                -0.00518,
                [
                    {"parameter": "mpc.Q", "from": 1.0, "value": 7.162},
                    {"parameter": "mpc.dt", "from": 1.0, "value": 0.02954},
                ],
            ),
            cond(
                "theorem2.recursive_feasibility",
                "fails",
                -2.0,
                [
                    {  # the checklist's form: the change under "edit", breaks per (id, reading)
                        "parameter": "terminal.epsilon",
                        "from": 0.08718,
                        "value": 33.33,
                        "edit": {"param": "terminal.epsilon", "action": "set", "value": 33.33},
                        "breaks": [{"id": "terminal.input_admissible", "reading": "literal", "margin": -1.0}],
                        "unsettled": [{"id": "assumption2.terminal_region", "reading": "structural"}],
                    },
                    {"param": "mpc.Q", "action": "set", "index": [1, 1], "value": 0.5, "breaks": []},
                    {
                        "parameter": "mpc.R",
                        "from": 1.0,
                        "value": 3.0,
                        "breaks": [],
                        "edit": {"param": "mpc.R", "action": "scale", "factor": 3.0},
                    },
                ],
            ),
            cond(
                "assumption3.terminal_decrease",
                "fails",
                -0.0006,
                [{"parameter": "mpc.dt", "value": None, "reason": long_reason}],
                summary="Delta V + L > 0 at x_l + (0, e, 0): the e_z^2 term is Q[1][1] e^2",
            ),
            cond("lemma1.prediction_error", "holds", 0.0, []),
        ],
    }


@pytest.mark.parametrize("width", [80, 120])
def test_check_text_fits_and_keeps_every_word(width: int) -> None:
    doc = _check_doc()
    text = render_check(doc, width=width)
    assert max(map(len, text.splitlines())) <= width
    # no table was cropped at the width: every row ends with its border
    assert all(
        ln.rstrip().endswith(("│", "┐", "┤", "┘")) for ln in text.splitlines() if ln and ln[0] in "│┌├└"
    )
    assert not RATIONAL.search(text)  # decimals, not raw rationals
    assert "-60.41" in text  # -8575860843164467/140737488355328 + pi/6
    verdicts, fixes = _tables(text)
    cells = [_squash(c) for row in verdicts + fixes for c in row]
    flat = "".join(cells)
    for c, row in zip(doc["conditions"], verdicts[1:], strict=True):
        assert c["id"] in text and _squash(row[0]) == _squash(c["id"] + c["equation"])
    # the words of every reason and summary survive the wrapping, whole, in their cell
    reason = doc["conditions"][2]["readings"]["literal"]["fix"][0]["reason"]
    assert _squash(reason) in cells
    assert _squash(doc["conditions"][2]["readings"]["literal"]["summary"]) in cells
    # fixes in words, what they break
    for words in (
        "scalempc.Qby7.162",
        "setmpc.dtto0.02954(now1)",
        "setterminal.epsilonto33.33(now0.08718)",
        "breaksterminal.input_admissible[literal];notsettledagain:assumption2.terminal_region[structural]",
        "setmpc.Q[1][1]to0.5",
        "scalempc.Rby3",
        "breaksnothing",
        "notcheckedagainsttheotherconditions",
    ):
        assert words in flat, words
    assert "0 (tight)" in text


def test_fix_text_forms() -> None:
    design = {"mpc": {"Q": [[1, 0], [0, 1]], "dt": 1.0}}
    assert fix_text({"parameter": "mpc.Q", "from": 1.0, "value": 7.1623}, design) == "scale mpc.Q by 7.162"
    assert fix_text({"parameter": "mpc.dt", "from": 1.0, "value": 0.5}, design) == "set mpc.dt to 0.5 (now 1)"
    assert (
        fix_text({"param": "mpc.Q", "action": "set", "index": [1, 1], "value": 2.0}) == "set mpc.Q[1][1] to 2"
    )
    assert fix_text({"param": "mpc.Q", "action": "scale", "factor": 7.16}) == "scale mpc.Q by 7.16"
    assert fix_breaks({"breaks": ["a", {"id": "b", "reading": "literal"}]}) == (("a", ""), ("b", "literal"))
    assert fix_breaks({}) == ()
    assert not is_fix({"parameter": "mpc.dt", "value": None, "reason": "none"})
    assert is_fix({"param": "mpc.Q", "action": "scale", "factor": 2.0})


def test_fmt_shows_decimals() -> None:
    assert fmt("-8575860843164467/140737488355328 + pi/6") == "-60.41"
    assert (
        fmt("e_z**2 - 39462558133348917753480739575025/5192296858534827628530496329220096 <= 0")
        == "e_z**2 - 0.0076 <= 0"
    )
    assert fmt(["1/3", 0.25]) == "[0.3333, 0.25]"
    assert fmt("plain words stay") == "plain words stay"


def test_design_rows_every_key() -> None:
    from rnmpc_verify import load_preset

    d = load_preset().to_dict()
    rows = design_rows(d)
    want = {(s, k) for s, v in d.items() if isinstance(v, dict) for k in v}
    assert {(s, k) for s, k, _ in rows} == want
    assert any(k == "pitch_max_deg" or "deg)" in v for _, k, v in rows)


def test_check_json_keeps_exact_values() -> None:
    """The text shows decimals; the JSON document is untouched (exact strings stay exact)."""
    doc = _check_doc()
    before = json.dumps(doc, sort_keys=True)
    render_check(doc, width=80)
    assert json.dumps(doc, sort_keys=True) == before
