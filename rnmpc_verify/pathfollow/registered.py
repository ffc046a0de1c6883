"""The path-following formulation's conditions, as registry entries (``formulation =
"path_following"``): the analogues of Theorems 1-3 (:mod:`.conditions` has the statements).

Each is a for-all condition: its problems are rebuilt from the design (so ``recheck`` binds
them like the paper's), and :mod:`.conditions`' function of the same name concludes from the
decided problems. This module only declares them; the work is imported when one is evaluated.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..theory.common import ReadingResult
from ..theory.condition import Condition, ForallCondition, ReadingContext, num
from ..theory.units import MarginUnit

if TYPE_CHECKING:
    from ..certify.problem import ForallProblem

__all__ = [
    "CONDITIONS",
    "PathFollowingCondition",
    "ProgressCondition",
    "TerrainCondition",
    "SensingCondition",
    "PROBLEM_BUDGET_S",
]

#: engine work budget per for-all problem [s at nominal rates, certify.work]: the leg-switch
#: claims settle in under 4000 cells (2 s) and decrease_sector's SOS needs the SDP share after
#: the interval's; a claim that cannot be decided costs the whole budget.
PROBLEM_BUDGET_S = 20.0
#: the leg-switch claims' budget, for a plan that enters T ~ D with little room (no step with
#: legswitch.ENTRY_ROOM): on the preset's lifted legs an entry at step 3 with 0.014 of sampled room
#: was not settled by 20 s of work and was by 80 s (measured; entering at step 4 it needs ~1 600 cells)
SWITCH_BUDGET_S = 100.0


@dataclass(frozen=True)
class PathFollowingCondition(ForallCondition):
    """A for-all entry whose problems are :func:`.conditions.problems` and whose conclusion is
    :mod:`.conditions`' function of the same name."""

    function: str = ""
    formulation: str = "path_following"
    fix_parameters: tuple[str, ...] = ()  # repair (rnmpc-verify repair) is the fix
    #: engine time per problem [s]; the checklist gives at least this much (its per-condition
    #: budget is sized for the paper's few problems)
    problem_budget_s: float = PROBLEM_BUDGET_S
    #: the problems the margin is read from, by name or name prefix (tightened until the
    #: margin's pair agrees)
    tighten: tuple[str, ...] = ()

    def problems(self, ctx: ReadingContext) -> list[ForallProblem]:
        from . import conditions

        return conditions.problems(ctx.design, self.id, ctx.reading)

    def conclude(
        self,
        ctx: ReadingContext,
        verdict: str,
        margin: float | None,
        evidence: dict[str, Any],
        counts: dict[str, int],
    ) -> ReadingResult:
        from . import conditions

        res: ReadingResult = getattr(conditions, self.function)(ctx.design, ctx.reading, evidence, margin)
        res.values.update(counts)
        return res

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        from . import conditions

        return conditions.exact_margins(ctx.design, self.id, ctx.reading)

    def margin_problems(self, names: Sequence[str]) -> tuple[str, ...]:
        # a prefix names a family (the leg switch's claims: one per pair and plan step)
        return tuple(n for n in names if any(n.startswith(t) for t in self.tighten))

    def unit(self, ctx: ReadingContext, result: ReadingResult) -> MarginUnit | None:
        # an empty tightened corridor fails in closed form, by e_bar - r_k in metres
        if self.function == "leg_switch" and result.evidence.get("kind") == "closed_form":
            return MarginUnit("m", "e_bar - r_k: the tightened corridor at the first empty step k")
        return self.margin_unit

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values
        if v.get("blocking"):
            return f"{result.verdict}: {v['blocking']}"
        kind = result.evidence.get("kind", "?")
        if result.verdict == "holds":
            # holds is proved from the certified claims; the aggregate's evidence kind ("sampled"
            # where a problem only searched for counterexamples stays open: terminal_ingredients'
            # decrease, implied by the certified sector claims) is not how it was proved
            how = "proved from certified claims"
            if kind == "closed_form":
                how = "closed form over certified claims"
            return f"holds: {how}, margin {num(result.margin)}"
        return f"{result.verdict}: {kind}, margin {num(result.margin)}"


@dataclass(frozen=True)
class TerrainCondition(Condition):
    """The closed-form entry of :mod:`.terrain`: every leg's reach clear of the charted solid."""

    formulation: str = "path_following"
    fix_parameters: tuple[str, ...] = ()  # repair lifts the legs

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        from . import terrain

        res: ReadingResult = terrain.evaluate(ctx.design, ctx.reading)
        return res

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None] | None:
        return None

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        from . import terrain

        return terrain.exact_margins(ctx.design, ctx.reading)

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values
        if v.get("blocking"):
            return f"{result.verdict}: {v['blocking']}"
        bad = [leg["leg"] for leg in v.get("legs", []) if leg["status"] != "clear"]
        where = f"; legs {bad} not clear" if bad else ""
        return f"{result.verdict}: rho = {num(v.get('rho'))} m, margin {num(result.margin)} m{where}"


@dataclass(frozen=True)
class ProgressCondition(Condition):
    """The closed-form entry of :mod:`.progress`: a positive floor of the along-track speed on
    every leg, and the certified arrival times it gives."""

    formulation: str = "path_following"
    fix_parameters: tuple[str, ...] = ()  # repair raises the surge floor

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        from . import progress

        res: ReadingResult = progress.evaluate(ctx.design, ctx.reading)
        return res

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None] | None:
        return None

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        from . import progress

        return progress.exact_margins(ctx.design, ctx.reading)

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values
        if v.get("blocking"):
            return f"{result.verdict}: {v['blocking']}"
        times = v.get("arrival_times_s")
        last = f", last leg left by t = {num(times[-1])} s" if times else ""
        return f"{result.verdict}: along-track speed >= {num(result.margin)} m/s{last}"


@dataclass(frozen=True)
class SensingCondition(Condition):
    """The closed-form entry of :mod:`.sensing`: uncharted terrain of ``[world.unknown]`` seen early
    enough to escape over it; alpha* and H* by bisection on exact verdicts."""

    formulation: str = "path_following"
    fix_parameters: tuple[str, ...] = ()

    def evaluate(self, ctx: ReadingContext) -> ReadingResult:
        from . import sensing

        res: ReadingResult = sensing.evaluate(ctx.design, ctx.reading)
        return res

    def fix_judge(self, ctx: ReadingContext) -> tuple[bool, float | None] | None:
        return None

    def exact_margins(self, ctx: ReadingContext) -> list[Any] | None:
        from . import sensing

        return sensing.exact_margins(ctx.design, ctx.reading)

    def summary(self, result: ReadingResult) -> str:
        v: dict[str, Any] = result.values

        def end(key: str, unit: str) -> str:
            b = v.get(key)
            if not b or b.get("certified") is None:
                return "none"
            hi = b.get("refuted")
            return f"{num(b['certified'])} {unit}" + ("" if hi is None else f" (refuted at {num(hi)} {unit})")

        head = (
            f"alpha* = {end('alpha_star_deg', 'deg')} at {v.get('alpha_star_at', '?')}, "
            f"H* = {end('height_star', 'm')} at {v.get('height_star_at', '?')}"
        )
        if v.get("class") is None:
            return f"{result.verdict}: no [world.unknown] (the chart only); under its premises {head}"
        why = f"; {v['blocking']}" if v.get("blocking") else ""
        return f"{result.verdict}: {v.get('reason', '')}; under its premises {head}{why}"


# The formulation's own tightening is the structural bound r_i = i gamma (the constraint
# tightening uses this formulation's structural error bound); the paper prints none
# for it, so the literal reading does not apply to the conditions that use the tightening
# (conditions.tightening still computes Remark 3's radii for comparison).
_STRUCTURAL = ("structural",)

CONDITIONS = (
    PathFollowingCondition(
        "pathfollow.terminal_ingredients",
        "Terminal set, law and cost on the nonlinear error map",
        "path following (analogue of (17), (19), Theorem 1)",
        "T = {xi^T P_T xi <= 1} robustly invariant under |w| <= w_bar, |K xi| <= q_bar, "
        "|theta_l + psi| <= theta_bar on every leg, V(xi+) - V(xi) + L <= 0 on T",
        function="terminal_ingredients",
        tighten=("pathfollow.pitch_rate",),
        margin_unit=MarginUnit(
            "deg/s",
            "pitch rate left on T: q_bar - the certified max |K xi| over T",
            ("values.pitch_rate_max_deg_s", "values.pitch_rate_certified_max_deg_s"),
        ),
    ),
    PathFollowingCondition(
        "pathfollow.recursive_feasibility",
        "Recursive feasibility on every leg",
        "path following (analogue of Theorem 2, (34))",
        "u_r in U, f(T) in T ~ D, T inside the tightened X_{N-1}: e_ext + r_{N-1} <= e_bar",
        depends_on=("pathfollow.terminal_ingredients",),
        readings=_STRUCTURAL,
        function="recursive_feasibility",
        margin_unit=MarginUnit(
            "m",
            "cross-track corridor left around T: e_bar - e_ext - r_{N-1}",
            ("evidence.rhs", "evidence.lhs"),
        ),
    ),
    PathFollowingCondition(
        "pathfollow.iss",
        "ISS of (e, psi) with a cross-track bound",
        "path following (analogue of Theorem 3, (35))",
        "|e_k| <= e_bar for k >= 1 and Delta J <= -L + sigma(gamma)",
        depends_on=("pathfollow.recursive_feasibility",),
        readings=_STRUCTURAL,
        function="iss",
        margin_unit=MarginUnit(
            "m",
            "cross-track corridor left around T (the bound |e| <= e_bar rests on it): "
            "e_bar - e_ext - r_{N-1}",
        ),
    ),
    PathFollowingCondition(
        "pathfollow.leg_switch",
        "Leg switch for every consecutive pair",
        "path following (switch of legs, Eq. (1))",
        "from every state of T_l in the switching window [s_sw, s_sw + W] of leg l, leg l+1's OCP "
        "has a feasible plan, and the window ends before the loop's arrival disc; the switching "
        "rule checks xi in T_l in the loop, and from any other state switches only onto a checked "
        "plan of leg l+1 (past the window: reported leg_switch_unproved, outside this guarantee)",
        depends_on=("pathfollow.recursive_feasibility",),
        readings=_STRUCTURAL,
        function="leg_switch",
        problem_budget_s=SWITCH_BUDGET_S,
        margin_unit=MarginUnit(
            "1", "least certified room over the switch claims, each normalised by its bound (1 - g/bound)"
        ),
        # not tightened: its 114 claims on the repaired preset, each from ~1e-2 to the 0.24 found,
        # would cost up to 15 000 cells apiece (an hour of check); its pair stays [4.1e-6, 0.255]
    ),
    ProgressCondition(
        "pathfollow.progress",
        "Progress along every leg, and certified arrival times",
        "path following (along-track rate of (2) on the pitch set (13), inputs (14))",
        "s_dot >= u_min cos(theta_bar + |theta_l|) - w_bar sin(theta_bar + |theta_l|) > 0 on every leg "
        "for the sampled plant, so each leg's switching window is passed by t_l = t_{l-1} + D_l / v_l + dt",
        depends_on=("pathfollow.iss", "pathfollow.leg_switch"),
        readings=_STRUCTURAL,
        margin_unit=MarginUnit("m/s", "least certified along-track speed floor over the legs (s_dot >= it)"),
    ),
    TerrainCondition(
        "pathfollow.terrain_clearance",
        "Every leg's corridor clear of the charted solid",
        "path following (analogue of the keep-out (12), on the chart of [world])",
        "dist(S_l, solid) >= e_bar + v_max dt + R + d_min for every leg l, S_l the leg's line over "
        "every along-track position its samples and predictions take (from its point of entry on: "
        "the along-track floor of pathfollow.progress keeps it from falling back)",
        depends_on=("pathfollow.iss", "pathfollow.leg_switch", "pathfollow.progress"),
        readings=_STRUCTURAL,
        margin_unit=MarginUnit(
            "m", "least clearance of a leg's reach beyond rho = e_bar + v_max dt + R + d_min"
        ),
    ),
    SensingCondition(
        "pathfollow.sensing",
        "Uncharted terrain seen early enough to climb over it",
        "path following (the finite field of view of Sec. III-C, (24)-(25), on the class of [world.unknown])",
        "every terrain of [world.unknown] (bumps on the chart, slope <= tan alpha, height <= H) that "
        "comes within rho of the reach is seen by the sonar in time: the escape after the worst latency "
        "1/f_s + dt keeps d_min (premises: cruise |psi| <= psi_c, the leg's frame, a clear start)",
        depends_on=("pathfollow.iss", "pathfollow.terrain_clearance"),
        readings=_STRUCTURAL,
        margin_unit=MarginUnit("deg", "slope room: alpha* - the file's alpha (none while premises stand)"),
    ),
)
