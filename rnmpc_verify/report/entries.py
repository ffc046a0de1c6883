"""The report's document model: frozen dataclasses whose leaves are display strings.

:func:`rnmpc_verify.report.build.build_document` fills them from a report document; the HTML and
Markdown templates lay them out and compute nothing. Margins are shown three ways: absolute
(``margin``, with the ``unit`` and ``quantity`` its condition declares), relative to the bound
in the same unit the condition names (``relative``), and ``tight`` when exactly 0 (the
condition holds with no room at all).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "Figure",
    "Fix",
    "Counterexample",
    "ProblemLine",
    "Formula",
    "ReadingEntry",
    "ConditionEntry",
    "SummaryRow",
    "Summary",
    "TerminalEntry",
    "ClaimEntry",
    "SeedRow",
    "ComparisonSection",
    "Report",
]


@dataclass(frozen=True)
class Figure:
    path: str  # relative to the report directory
    caption: str


@dataclass(frozen=True)
class Fix:
    """One "what would make it hold" answer: a change and what it does to the other conditions."""

    parameter: str
    text: str  # what it does: "scale mpc.Q by 7.16", "set mpc.dt to 0.02954 (now 1)"
    current: str
    value: str
    change: str  # relative change, e.g. "-97.4%" or "x 7.16e+07"
    note: str  # how the value was found
    breaks: tuple[tuple[str, str], ...]  # (id, reading) that held before and fail with the change
    unsettled: tuple[tuple[str, str], ...]  # (id, reading) the short re-check could not settle
    breaks_known: bool  # False: the checklist did not re-run the others on the change
    cost: str  # all of it in words
    practical: str = ""  # "outside the practical range [low, high]", or ""


@dataclass(frozen=True)
class Formula:
    name: str
    latex: str
    mathml: str  # presentation MathML ("" when the expression was not available)


@dataclass(frozen=True)
class Counterexample:
    """A point where the claimed inequality is violated, with both sides' values.

    ``inequality`` is simplified and in decimals (``inequality_mathml`` the same as MathML);
    ``exact_inequality`` is the inequality as re-checked; each point coordinate is given as a
    decimal and exactly (the templates print the decimals: exact rationals stay in the JSON).
    """

    problem: str
    point: tuple[tuple[str, str, str], ...]  # (name, decimal, exact; "" when the decimal reads the same)
    inequality: str
    inequality_mathml: str
    exact_inequality: str
    lhs: str
    rhs: str
    constraints: tuple[str, ...]  # the constraints of the set at the point (value <= 0: inside)
    found_by: str


@dataclass(frozen=True)
class ProblemLine:
    """One for-all problem a condition was decided by."""

    name: str
    status: str  # certified | refuted | inconclusive
    method: str
    max_found: str
    sup_bound: str
    elapsed: str


@dataclass(frozen=True)
class ReadingEntry:
    reading: str
    verdict: str
    margin: str  # absolute, signed
    relative: str  # the margin relative to its bound ("" when the bound is 0 or unknown)
    unit: str  # the condition's declared unit (theory.units.UNITS)
    quantity: str  # what the margin is measured on, in words
    tight: bool  # margin exactly 0
    why: str  # the one-line summary
    evidence_kind: str
    inequality: str
    lhs: str
    rhs: str
    argument: str
    derivation: tuple[Formula, ...]
    counterexamples: tuple[Counterexample, ...]
    more_counterexamples: int  # not shown here (all are in evidence.json)
    problems: tuple[ProblemLine, ...]
    fixes: tuple[Fix, ...]  # a change that makes it hold
    no_fix: tuple[tuple[str, tuple[str, ...]], ...]  # (why none can, the parameters)


@dataclass(frozen=True)
class ConditionEntry:
    id: str
    anchor: str
    title: str
    equation: str
    statement: str
    depends_on: tuple[str, ...]
    readings: tuple[ReadingEntry, ...]
    values: tuple[tuple[str, tuple[str, ...]], ...]  # (name, one value per reading), side by side
    readings_differ: bool
    # every reading's card is the same but for its name: the report shows it once ("both readings")
    readings_same: bool = False
    same_label: str = ""  # the shared card's heading: "both readings", "all 3 readings"
    no_design_can: str = ""  # why no design can satisfy it ("" when a design can, or unknown)
    obligation: str = ""  # the proof obligation that shows it
    # "no design with <premises> can satisfy it" / "... gets its conclusion" (tables.no_design_label)
    no_design_label: str = ""


@dataclass(frozen=True)
class SummaryRow:
    id: str
    anchor: str
    title: str
    equation: str
    verdicts: tuple[str, ...]  # one per reading
    margins: tuple[str, ...]  # "relative (absolute unit)" per reading
    tight: tuple[bool, ...]
    why: str
    no_design_can: str
    no_design_label: str = ""


@dataclass(frozen=True)
class Summary:
    readings: tuple[str, ...]
    # (reading, holds, fails, inconclusive, not established)
    counts: tuple[tuple[str, int, int, int, int], ...]
    rows: tuple[SummaryRow, ...]
    headline: str
    all_hold: bool
    most_useful: str = ""  # the one "most useful change" line (tables.most_useful_text)


@dataclass(frozen=True)
class TerminalEntry:
    """The terminal level chosen for one reading (Eq. 23) and the bounds that constrain it."""

    reading: str
    epsilon: str
    epsilon_f: str
    admissible: bool
    reason: str
    bounds: tuple[tuple[str, str, str], ...]  # (side, value, source)


@dataclass(frozen=True)
class ClaimEntry:
    claim: str
    sentence: str  # "the paper says ...: confirmed|refuted, <the numbers>"
    outcome: str  # confirmed | refuted | not decided
    verdict: str
    margin: str
    values: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class SeedRow:
    seed: int
    cells: tuple[tuple[str, str, str], ...]  # per controller: (end, min clearance, mean closest)
    claims: tuple[str, ...]  # verdict per claim


@dataclass(frozen=True)
class ComparisonSection:
    world: str
    disturbance: str
    controllers: tuple[str, ...]
    rows: tuple[tuple[str, tuple[str, ...]], ...]  # (metric, one cell per controller)
    claims: tuple[ClaimEntry, ...]
    seed_rows: tuple[SeedRow, ...]  # only with more than one seed
    claims_held: tuple[tuple[str, int, int], ...]  # (claim, runs where it holds, runs)
    wall_time: tuple[tuple[str, str], ...]
    # one line per controller: the run's outcome (collision, below d_min, ...) and the controller
    # calls slower than dt (a wall-clock measurement)
    outcomes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Report:
    title: str
    design: str
    source: str
    version: str
    generated: str
    timings: tuple[tuple[str, str], ...]
    options: tuple[tuple[str, str], ...]
    summary: Summary
    conditions: tuple[ConditionEntry, ...]
    terminal: tuple[TerminalEntry, ...]
    comparison: ComparisonSection | None
    figures: tuple[Figure, ...]
    design_table: tuple[tuple[str, str, str], ...]  # (section, key, value)
    evidence_file: str = "evidence.json"
    notes: tuple[str, ...] = field(default=())
    recheck: str = ""  # the exact re-check of the evidence, in one line
    recheck_failures: tuple[str, ...] = ()
    schema_version: str = ""
