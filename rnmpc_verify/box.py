"""``rnmpc-verify check FILE --box KEY=LO:HI``: the conditions proved for every value of a design
key in a box, not for a sample of them.

The box is checked at a few values of the key (probes: the upper end always; where a routed
claim does not hold there, the lower end and, per such claim, bisections between the largest
value where it holds and the next value checked, :data:`BISECTIONS`), each probe a check of the
design with that one key changed. What the probes prove about the *whole* box is derived by the
kernel (:func:`.kernel.box.derive`), per condition and reading, by the condition's route:

=====================================  ========  ==================================================
conditions                             route     why every value of the box is covered
=====================================  ========  ==================================================
path following: terminal ingredients,  (c)       each declares (its :class:`.theory.monotone.Monotone`,
recursive feasibility, ISS, leg                  beside the condition) that it can only be lost as
switch, progress, terrain clearance;             w_bar grows: its statement reads w_bar only through
sensing without ``[world.unknown]``;             rates (gamma, the switching window, v_max, the
paper: ``property1.lipschitz``                   speed floors; L_f, free of w_bar) whose
                                                 derivative is proved >= 0 on the box in arb, and
                                                 is implied by itself with those rates larger. A
                                                 check at the upper end that holds then holds on
                                                 [LO, that value]; a refutation at a value holds
                                                 on [that value, HI]
paper: ``eq33.horizon``                (b)       its closed form as exact margins in w_bar
                                                 (``boundary``): the infimum over each stretch
                                                 between probes proved > 0 by bisection in arb
every other condition                  -         none: a refuted probe is a refutation, the rest of
                                                 the box is undecided (named so)
=====================================  ========  ==================================================

Route (a) (the key as a variable of the for-all problems' branch-and-bound) is not built: the
path-following claims are implied by their upper end's (the monotone argument), and the paper's
other conditions declare no route: Lemma 1's radii and the prediction error they bound both grow
with w_bar, and eps, eps_f of (23) are chosen per design, so no monotonicity is derived for them.
The SOS-certified claims (the decrease) do not read w_bar. Where the monotone argument needs the
design's terminal ingredients and corridor to be the file's (not synthesised from w_bar), it
says so and the condition has no route on such a design.

Switching points: the leg switch and the terrain clearance read the switching points that the
plan search picks by sampling at the design's own value. Over a box they are those picked at the
upper end, held fixed (each entry says so): the box proves the conditions for every w_bar in it
with those switching points, which a controller at any w_bar of the box may use; a search at
another value may pick others, which the box does not speak about.

A verdict over the box is ``holds`` when the condition and every premise hold on the whole box;
``fails`` when its own claim is refuted at a value of the box (the value, with its check's
counterexample); otherwise ``not established`` or ``inconclusive``, with the sub-boxes where the
claim holds and where it fails. Keys: ``limits.heave_max`` (:data:`KEYS`). The file's own value
need not lie in the box: the box is a statement about the designs with the key in it and every
other key the file's.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import Any

from .certify.checklist import run_checklist
from .certify.results import Checklist
from .design import Design
from .kernel.box import KEYS, Box, BoxError, check_box_spec, parse_box
from .settings import EULER_READINGS

__all__ = [
    "BoxError",
    "Box",
    "BoxResult",
    "parse_box",
    "check_box_spec",
    "box_check",
    "KEYS",
    "BISECTIONS",
]

#: bisections per routed claim that does not hold at the upper end, and the most probes a box
#: checks in all (a box document holds at most 64)
BISECTIONS = 4
MAX_PROBES = 32


@dataclass(frozen=True)
class BoxResult:
    design: Design
    box: Box
    readings: tuple[str, ...]
    scope: tuple[str, ...]  # the conditions checked (closed under depends_on)
    probes: tuple[tuple[float, Checklist], ...]
    entries: tuple[dict[str, Any], ...]

    @property
    def exit_code(self) -> int:
        """0: every condition holds over the box in every reading; 1 otherwise."""
        return 0 if self.entries and all(e["verdict"] == "holds" for e in self.entries) else 1

    def probe(self, value: float) -> Checklist:
        return next(cl for v, cl in self.probes if v == value)


def _own(cl: Checklist) -> dict[tuple[str, str], str]:
    return {(c.id, r): res.claim_verdict for c in cl.conditions for r, res in c.readings.items()}


Tell = Callable[[str], None]


def box_check(
    design: Design,
    box: Box,
    readings: Sequence[str] = EULER_READINGS,
    budget_s: float | None = None,
    bisections: int = BISECTIONS,
    progress: Tell | None = None,
    conditions: Collection[str] | None = None,
    max_probes: int = MAX_PROBES,
    also: Sequence[float] = (),
) -> BoxResult:
    """Every registered condition of the design's formulation over ``box`` (module docstring),
    or those in ``conditions`` and every condition they rest on, at most ``max_probes`` checks
    (1 to :data:`MAX_PROBES`); ``also``: values of the box checked next after the upper end
    (a design's own value, so that its verdict is in the box's)."""
    from .kernel.box import NONE, entries_for, route_of
    from .progress import Step
    from .theory import dependencies, registry

    tell: Tell = progress or (lambda m: None)
    if not 1 <= max_probes <= MAX_PROBES:
        raise BoxError(f"probes: from 1 to {MAX_PROBES}, got {max_probes}")
    check_box_spec(design, box.key, box.lo, box.hi)
    readings = tuple(readings)
    specs = registry.conditions(design.formulation.kind)
    known = [c.id for c in specs]
    for cid in conditions or ():
        if cid not in known:
            raise BoxError(f"condition {cid}: not a condition of the {design.formulation.kind} formulation")
    scope = tuple(known) if conditions is None else dependencies.closure(specs, conditions)
    routed = {
        (c.id, r)
        for c in specs
        for r in readings
        if c.id in scope and r in c.readings and route_of(c, design, r, box.key, box.lo, box.hi).kind != NONE
    }
    seen: dict[Any, Any] = {}
    probes: dict[float, Checklist] = {}

    def look(v: float) -> None:
        """Check the design at v (once)."""
        if v not in probes:
            tell(Step("box", len(probes), len(probes) + 1, f"{box.key} = {v!r}", unit="values"))
            probes[v] = run_checklist(
                design.replace(box.key, v),
                readings=readings,
                budget_s=budget_s,
                fixes=False,
                seen=seen,
                conditions=None if conditions is None else scope,
            )

    look(box.hi)
    for v in also:
        if box.lo <= v <= box.hi and len(probes) < max_probes:
            look(float(v))
    short = [k for k in sorted(routed) if _own(probes[box.hi]).get(k) != "holds"]
    if short and box.lo < box.hi and max_probes > 1:
        look(box.lo)
    for k in short if box.lo < box.hi else ():
        # bisect between the largest value where this claim holds and the next value checked
        for _ in range(bisections):
            held = [v for v in probes if _own(probes[v]).get(k) == "holds"]
            if not held or len(probes) >= max_probes:
                break
            good = max(held)
            above = [v for v in probes if v > good]
            if not above:
                break
            bad = min(above)
            m = good + (bad - good) / 2
            if m in (good, bad):
                break
            look(m)
    tell(Step("box", len(probes), len(probes), "done", unit="values"))
    verdicts = {v: _own(cl) for v, cl in probes.items()}
    entries = entries_for(design, box.key, box.lo, box.hi, readings, verdicts, scope)
    return BoxResult(design, box, readings, scope, tuple(sorted(probes.items())), tuple(entries))
