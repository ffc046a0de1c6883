"""The RNMPC in path-following form: follow each leg, not a point.

Let leg l run from waypoint l-1 (the start for l = 0) to waypoint l, with pitch theta_l (Eq. 1),
xi = (e, psi) its cross-track and pitch error (:mod:`rnmpc_verify.pathfollow.dynamics`),
s the along-track coordinate (s < 0 before waypoint l), T = {xi^T P_T xi <= 1} the synthesized
terminal set, K the terminal law, u_r the cruise surge, e_bar the corridor and r_i the
tightening of ``pathfollow.conditions.tightening`` for the controller's reading.

=============================  ==============================================  ========================
item                            rule                                            code
=============================  ==============================================  ========================
OCP                             :mod:`.pathfollow_ocp` (shared skeleton          :class:`PathTranscription`
                                :class:`.transcription.Shooting`)
terminal ingredients            the file's (u_r, K, P_T, P_V), else synthesized  ``pathfollow.synthesis``
leg switch (legswitch)          in the window s in [s_sw(l), s_sw(l) + W]: from  ``pathfollow.switchrule``
                                a state proved in T_l, or onto a checked plan    :meth:`_switch`
                                of leg l+1; else stay on leg l (extended past
                                the waypoint); at the first sample past the
                                window, switch and say it is unproved; never
                                behind the loop's own waypoint index
fallbacks                       the paper controller's chain (checked answers    :mod:`.fallback`
                                only); then the rejoin (below); then the
                                shifted plan, then the safe command (:mod:`.safe`)
rejoin                          the same OCP with the corridor and terminal      status ``"rejoin"``
                                rows free, obstacles, U and theta_bar hard
=============================  ==============================================  ========================

The contract is the paper controller's (:class:`.rnmpc.RNMPC`): every solver answer is checked
against every row (:meth:`PathTranscription.check`) before use, and one that fails is never
applied; a design whose ingredients do not exist or whose tightened corridor is empty gets status
``"infeasible"`` and the safe plan at every call, with the reason in the events. A pair of legs
with no sampled switching point switches at s >= 0 (the waypoint), and the event says so.

The rejoin is a deviation the certified conditions do not cover (they leave obstacles out, as
Theorem 2 does): an obstacle that blocks the corridor makes the corridor OCP infeasible, and
without it a state once outside the tightened corridor could never return (every later OCP is
infeasible, and the safe command climbs for ever). Its answers are checked like any other, are
never reported as ``"ok"`` (status ``"rejoin"``, stage ``"rejoin:<solver>"``), and the report
counts them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import Design
from ..errors import DesignError, SolverError
from ..model import nominal_numpy
from .base import Circle, ControlOutput, Observation
from .codegen import BufferedFunction
from .fallback import (
    DEFAULT_FALLBACKS,
    FALLBACKS,
    certified_chain,
    clip_inputs,
    safe_plan,
    shifted_plan,
)
from .pathfollow_ocp import PathPlanCheck, PathTranscription
from .safe import safe_command
from .solvers import DEFAULT_SOLVER, SOLVERS, SolverSet, transcription

__all__ = [
    "PathFollowingRNMPC",
    "PathSetup",
    "path_setup",
    "Legs",
    "follow_leg",
    "legs_followed",
    "PathPlanCheck",
    "PathTranscription",
]

_BUCKETS = (2, 4)


@dataclass(frozen=True)
class Legs:
    """The mission's legs: end point (x_l, z_l) and pitch theta_l of each (Eq. 1)."""

    ends: np.ndarray  # (L, 2)
    pitches: np.ndarray  # (L,)

    @classmethod
    def of(cls, design: Design) -> Legs:
        return cls(np.array(design.mission.waypoints, float), np.array(design.mission.reference_pitches()))

    def errors(self, x: np.ndarray, leg: int) -> tuple[float, float, float]:
        """(e, s, psi) of the state x for leg ``leg`` (the frame of ``pathfollow.dynamics``)."""
        th = float(self.pitches[leg])
        dx, dz = float(x[0] - self.ends[leg, 0]), float(x[1] - self.ends[leg, 1])
        return (
            math.sin(th) * dx + math.cos(th) * dz,
            math.cos(th) * dx - math.sin(th) * dz,
            float(x[2]) - th,
        )


@dataclass(frozen=True)
class PathSetup:
    """What the controller imposes, computed once per design and reading."""

    ingredients: Any  # pathfollow.synthesis.TerminalIngredients, None when none exists
    corridor: float
    radii: tuple[float, ...]  # r_i, i = 0..N
    switch_points: tuple[float | None, ...]  # s_sw per consecutive pair (None: none sampled)
    reason: str | None  # why the OCP is empty (None: it is not)
    rule: Any = None  # pathfollow.switchrule.SwitchRule (None where the OCP is empty)


_SETUPS: dict[tuple[str, str], PathSetup] = {}


def path_setup(design: Design, reading: str = "structural") -> PathSetup:
    """The ingredients, corridor, radii and switching points of a path-following design (cached)."""
    from ..pathfollow.conditions import corridor, tightening
    from ..pathfollow.legswitch import plan_switch
    from ..pathfollow.switchrule import SwitchRule
    from ..pathfollow.synthesis import synthesize

    key = (repr(design.raw_toml), reading)
    if key in _SETUPS:
        return _SETUPS[key]
    radii = tightening(design, reading)
    n = design.mpc.horizon
    try:
        ti = synthesize(design)
    except SolverError as exc:
        res = PathSetup(None, math.nan, radii, (), f"no terminal ingredients: {exc}")
        _SETUPS[key] = res
        return res
    e_bar = corridor(design, ti)
    empty = [i for i in range(1, n) if not (e_bar - radii[i] > 0)]
    reason = (
        f"{reading} reading: tightened corridor X_{empty[0]} is empty "
        f"(e_bar - r_{empty[0]} = {e_bar - radii[empty[0]]:.6g} m)"
        if empty
        else None
    )
    sw: tuple[float | None, ...] = ()
    rule = None
    if reason is None:
        plans = [plan_switch(design, ti, j, e_bar, radii) for j in range(len(design.mission.waypoints) - 1)]
        sw = tuple(None if pl is None else pl.s_sw for pl in plans)
        rule = SwitchRule(design, ti, sw)
    res = PathSetup(ti, float(e_bar), tuple(float(r) for r in radii), sw, reason, rule)
    _SETUPS[key] = res
    return res


def follow_leg(legs: Legs, leg: int, waypoint_index: int) -> int:
    """The leg the loop's waypoint index forces: never behind it (the rule of
    :mod:`rnmpc_verify.pathfollow.switchrule` moves on from there)."""
    return min(max(leg, waypoint_index), len(legs.pitches) - 1)


def legs_followed(design: Design, traj: Any) -> np.ndarray:
    """The leg the controller followed at each control sample of a trajectory, from its
    ``leg_switch`` events (the rule's outcome may rest on a solve, so it is read, not replayed)."""
    t_ctrl = np.asarray(traj.t_ctrl, float)
    out = np.zeros(len(t_ctrl), dtype=int)
    for ev in traj.events:
        msg = str(getattr(ev, "detail", ""))
        if getattr(ev, "kind", "") == "controller" and msg.startswith("leg_switch: "):
            to = int(msg.split("->")[1].split()[0])
            k = int(np.searchsorted(t_ctrl, float(ev.t) - 1e-9, side="left"))
            out[k:] = to
    return out


class PathFollowingRNMPC:
    """The path-following RNMPC: call once per control sample with an :class:`Observation`.

    Parameters as :class:`.rnmpc.RNMPC` where they carry over: ``reading`` ("structural" or
    "literal": the tightening r_i), ``solver`` (any of :data:`SOLVERS` but ``"fatrop"``, whose
    stage structure is the paper OCP's), ``fallbacks``, ``max_circles``, ``compiler``,
    ``solvers``, ``step1_certificate``. The terminal constraint is always imposed.
    """

    def __init__(
        self,
        design: Design,
        reading: str = "structural",
        solver: str = DEFAULT_SOLVER,
        fallbacks: Sequence[str] = DEFAULT_FALLBACKS,
        max_circles: int = 8,
        compiler: str | None = "auto",
        solvers: SolverSet | None = None,
        step1_certificate: bool = True,
    ) -> None:
        if not design.formulation.path_following:
            raise DesignError('PathFollowingRNMPC needs [formulation] kind = "path_following"')
        if reading not in ("structural", "literal"):
            raise DesignError(
                f"PathFollowingRNMPC: reading must be 'structural' or 'literal', got {reading!r}"
            )
        if solver not in SOLVERS or solver == "fatrop":
            raise DesignError(f"PathFollowingRNMPC: solver must be one of {SOLVERS[:-1]}, got {solver!r}")
        bad = [f for f in fallbacks if f not in FALLBACKS]
        if bad:
            raise DesignError(f"PathFollowingRNMPC: unknown fallback(s) {bad}; choose from {FALLBACKS}")
        if not (isinstance(max_circles, int) and max_circles >= 1):
            raise DesignError(
                f"PathFollowingRNMPC: max_circles must be a positive integer, got {max_circles!r}"
            )
        self.design, self.reading, self.solver = design, reading, solver
        self.fallbacks, self.max_circles, self.compiler = tuple(fallbacks), max_circles, compiler
        self.solvers = solvers if solvers is not None else SolverSet(compiler)
        self.step1_certificate = bool(step1_certificate)
        self.setup = path_setup(design, reading)
        self.legs = Legs.of(design)
        N = design.mpc.horizon
        self.infeasible_reason = self.setup.reason
        self.position_radii = np.asarray(self.setup.radii, dtype=float)
        self.pitch_radii = np.zeros(N + 1)  # psi is exact under heave (pathfollow.dynamics)
        self._reach = N * design.limits.surge_max * design.mpc.dt
        self._rr_base = design.vehicle.collision_radius + design.mpc.safe_distance
        self._pos_max = float(np.max(self.position_radii[1:]))
        self.buckets = tuple(sorted({min(b, max_circles) for b in _BUCKETS} | {max_circles}))
        self._trs: dict[int, PathTranscription] = {}
        self._gfuns: dict[int, BufferedFunction] = {}
        self._keys: dict[int, tuple] = {}
        self.reset()

    def reset(self) -> None:
        """Forget the previous plan and start on the first leg."""
        self._prev_inputs: np.ndarray | None = None
        self.lam_x: np.ndarray | None = None
        self.lam_g: np.ndarray | None = None
        self._shift = 0
        self._bucket = -1
        #: the leg followed (leg l ends at waypoint l)
        self.leg = 0

    # ---- the call
    def __call__(self, obs: Observation) -> ControlOutput:
        t0 = time.perf_counter()
        x0 = np.asarray(obs.state, dtype=float).reshape(3)
        events: list[str] = []
        if self.infeasible_reason is not None:
            plan, inputs = safe_plan(self.design, x0)
            events.append(f"infeasible: {self.infeasible_reason}")
            return ControlOutput.of(t0, plan, inputs, "infeasible", "infeasible", events)
        if not np.all(np.isfinite(x0)):
            N = self.design.mpc.horizon
            inputs = np.tile(safe_command(self.design, float(x0[2])), (N, 1))
            events.append(f"invalid_observation: state {x0.tolist()} not finite; safe command")
            return ControlOutput.of(t0, np.tile(x0, (N + 1, 1)), inputs, "safe_stop", "safe_stop", events)
        leg = follow_leg(self.legs, self.leg, obs.waypoint_index)
        if leg != self.leg:
            s = self.legs.errors(x0, self.leg)[1]
            events.append(f"leg_switch: {self.leg} -> {leg} at s = {s:.3f} m (the loop's waypoint index)")
            self.leg, self.lam_x, self.lam_g = leg, None, None
        circles = tuple(
            c
            for c in obs.circles
            if math.isfinite(c.x) and math.isfinite(c.z) and math.isfinite(c.radius) and c.radius >= 0
        )
        if len(circles) < len(obs.circles):
            events.append(f"invalid_circles: dropped {len(obs.circles) - len(circles)}")
        if self.leg < len(self.legs.pitches) - 1:
            switched = self._switch(t0, x0, circles, events)
            if switched is not None:
                return switched
        out = self._solve(t0, x0, circles, events)
        assert out is not None  # relaxed: the chain ends in the safe plan
        return out

    def _switch(
        self, t0: float, x0: np.ndarray, circles: tuple[Circle, ...], events: list[str]
    ) -> ControlOutput | None:
        """The switching rule (:mod:`rnmpc_verify.pathfollow.switchrule`) from the current leg l:
        moves to leg l+1 where a route says so; returns leg l+1's output where it took a solve
        to decide (the ``checked_plan`` route), else None (the caller solves the leg now followed)."""
        leg = self.leg
        s = self.legs.errors(x0, leg)[1]
        route, m = self.setup.rule.route(leg, x0, s)
        if route == "stay":
            return None
        level = "" if m is None else f", x'P_T x = {m.level:.6g}"
        head = f"leg_switch: {leg} -> {leg + 1} at s = {s:.3f} m"
        if route != "try":
            why = {
                "terminal_set": "from T_l, proved (the certified claims)",
                "collinear": "collinear legs",
                "no_plan": "no sampled switching point: at the waypoint, no claim",
                "window_passed": "past the window, not in T_l and no checked plan of the next leg",
            }[route]
            events.append(f"{head} ({why}{level})")
            if route == "window_passed":
                events.append(f"leg_switch_unproved: {leg} -> {leg + 1}: outside the certified guarantee")
            self.leg, self.lam_x, self.lam_g = leg + 1, None, None
            return None
        # the state is not proved in T_l: switch only onto a checked plan of leg l+1's OCP
        kept = (self._prev_inputs, self._shift, self.lam_x, self.lam_g, self._bucket)
        self.leg, self.lam_x, self.lam_g = leg + 1, None, None
        trial = [*events, f"{head} (onto a checked plan of leg {leg + 1}{level})"]
        out = self._solve(t0, x0, circles, trial, relax=False)
        if out is not None:
            return out
        tried = trial[len(events) + 1 :]
        self._prev_inputs, self._shift, self.lam_x, self.lam_g, self._bucket = kept
        self.leg = leg
        events.append(
            f"leg_switch_deferred: {leg} -> {leg + 1} at s = {s:.3f} m: not in T_l{level} and no "
            f"checked plan of leg {leg + 1} ({'; '.join(tried) or 'no answer'})"
        )
        return None

    def _solve(
        self, t0: float, x0: np.ndarray, circles: tuple[Circle, ...], events: list[str], relax: bool = True
    ) -> ControlOutput | None:
        """Leg ``self.leg``'s OCP through the fallback chain; with ``relax`` False, only a checked
        answer of the corridor OCP (None where there is none: no rejoin, no fallback plan)."""
        relevant, extra = self._select_circles(x0, circles, events)
        M = next(b for b in self.buckets if b >= len(relevant))
        if M != self._bucket:  # multipliers belong to one slot count
            self.lam_x = self.lam_g = None
            self._bucket = M
        tr = self._transcription(M)
        self.solvers.function(self.solver, tr, self.config_key(M))
        events += self.solvers.take_notes()
        p = np.zeros(3 + 3 * M)
        p[0:2] = self.legs.ends[self.leg]
        p[2] = self.legs.pitches[self.leg]
        lbg, ubg = tr.lbg.copy(), tr.ubg.copy()
        for m in range(M):
            if m < len(relevant):
                _, c, rr = relevant[m]
                p[3 + 3 * m : 6 + 3 * m] = (c.x, c.z, rr)
                lbg[tr.ig_obs[:, m]] = 0.0
            else:  # an unused slot: far away, its rows free
                p[3 + 3 * m : 6 + 3 * m] = (x0[0] + 1e5, x0[1], 0.0)
        ans, solves, spent = certified_chain(self, tr, M, x0, p, lbg, ubg, True, relevant, extra, events)
        status = "ok"
        if ans is None and not relax:
            return None
        if ans is None and solves > 0:
            # the corridor OCP has no checked answer (no solver runs where step 1 is proved
            # infeasible): rejoin with the corridor and terminal rows free (obstacles, U and
            # theta_bar stay hard); outside the certified guarantee
            lbg[tr.ig_corr], ubg[tr.ig_corr] = -math.inf, math.inf
            lbg[tr.ig_term], ubg[tr.ig_term] = -math.inf, math.inf
            events.append("rejoin: corridor and terminal rows relaxed")
            ans, n2, t2 = certified_chain(self, tr, M, x0, p, lbg, ubg, True, relevant, extra, events)
            solves, spent, status = solves + n2, spent + t2, "rejoin"
        if ans is not None:
            plan, inputs = tr.unpack(ans.w)
            inputs = clip_inputs(inputs, self.design.limits)
            self._prev_inputs, self._shift = inputs, 0
            self.lam_x, self.lam_g = ans.lam_x, ans.lam_g
            stage = ans.stage if status == "ok" else f"rejoin:{ans.stage}"
            return ControlOutput.of(t0, plan, inputs, status, stage, events, solves, spent)
        shifted = shifted_plan(self.design, self._prev_inputs, self._shift, x0, circles)
        self.lam_x = self.lam_g = None
        if shifted is not None:
            plan, inputs = shifted
            self._shift += 1
            self._prev_inputs = inputs
            events.append("fallback:shifted_plan")
            return ControlOutput.of(t0, plan, inputs, "shifted_plan", "shifted_plan", events, solves, spent)
        plan, inputs = safe_plan(self.design, x0)
        self._prev_inputs, self._shift = None, 0
        events.append("fallback:safe_stop")
        return ControlOutput.of(t0, plan, inputs, "safe_stop", "safe_stop", events, solves, spent)

    # ---- pieces the fallback chain uses (the names of .rnmpc.RNMPC)
    def config_key(self, M: int) -> tuple:
        """What a transcription and its solvers depend on (the cache key)."""
        key = self._keys.get(M)
        if key is None:
            d, ti = self.design, self.setup.ingredients
            key = (
                "path_following",
                repr(d.mpc),
                repr(d.limits),
                repr(ti),
                self.setup.radii,
                self.setup.corridor,
                M,
            )
            self._keys[M] = key
        return key

    def _transcription(self, M: int) -> PathTranscription:
        tr = self._trs.get(M)
        if tr is None:
            ti, e_bar = self.setup.ingredients, self.setup.corridor
            q_e = float(self.design.mpc.weights()[0][1, 1])
            scale = 1.0 / max(q_e * e_bar**2 * self.design.mpc.horizon, 1e-12)
            tr = transcription(
                self.config_key(M),
                lambda: PathTranscription(
                    self.design,
                    self.setup.radii,
                    e_bar,
                    ti.cruise_speed,
                    np.array(ti.terminal_set),
                    np.array(ti.terminal_cost),
                    M,
                    scale,
                ),
            )
            self._trs[M] = tr
            self._gfuns[M] = BufferedFunction.of(tr.gfun)
        return tr

    def gfun(self, M: int) -> BufferedFunction:
        self._transcription(M)
        return self._gfuns[M]

    def prepare(self) -> tuple[str, ...]:
        """Build (compile or load) the primary solver for every slot count now."""
        if self.infeasible_reason is not None:
            return ()
        for M in self.buckets:
            self.solvers.function(self.solver, self._transcription(M), self.config_key(M))
        return tuple(self.solvers.take_notes())

    def warm_guess(self, tr: PathTranscription, x0: np.ndarray) -> np.ndarray:
        """The previous inputs shifted by one step (the terminal law after them), rolled from x0."""
        if self._prev_inputs is None:
            return self.stop_guess(tr, x0)
        return tr.pack(*self._roll(x0, self._prev_inputs[1:]))

    def stop_guess(self, tr: PathTranscription, x0: np.ndarray) -> np.ndarray:
        """The cold guess: the saturated terminal law u = u_r, q = sat(K xi) from x0."""
        return tr.pack(*self._roll(x0, np.zeros((0, 2))))

    def _roll(self, x0: np.ndarray, head: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d, ti = self.design, self.setup.ingredients
        N, lim = d.mpc.horizon, d.limits
        plan = np.empty((N + 1, 3))
        inputs = np.empty((N, 2))
        plan[0] = x0
        ke, kp = ti.gain
        for i in range(N):
            if i < head.shape[0]:
                inputs[i] = head[i]
            else:
                e, _, psi = self.legs.errors(plan[i], self.leg)
                q = min(lim.pitch_rate_max, max(-lim.pitch_rate_max, ke * e + kp * psi))
                inputs[i] = (ti.cruise_speed, q)
            plan[i + 1] = nominal_numpy(plan[i], inputs[i], d.mpc.dt)
        return plan, inputs

    def _select_circles(
        self, x0: np.ndarray, circles: tuple[Circle, ...], events: list[str]
    ) -> tuple[list[tuple[float, Circle, float]], tuple[Circle, ...]]:
        """The circles a plan can reach within the horizon, nearest first; those past max_circles."""
        relevant = []
        for c in circles:
            rr = c.radius + self._rr_base
            gap = math.hypot(x0[0] - c.x, x0[1] - c.z) - rr - self._pos_max
            if gap <= self._reach + 1.0:
                relevant.append((gap, c, rr))
        relevant.sort(key=lambda t: t[0])
        M = self.max_circles
        if len(relevant) <= M:
            return relevant, ()
        events.append(
            f"circle_slots_full: {len(relevant)} reachable circles, the nearest {M} constrain the "
            "solver, the rest only the check of its answer"
        )
        return relevant[:M], tuple(c for _, c, _ in relevant[M:])
