"""The robust NMPC of Eq. (9) in CasADi, with a checked fast solve and a fallback chain.

Symbols (the paper's notation; the model comes from :mod:`rnmpc_verify.model`, never retyped):

===================================  ===================  =============================================
Transcription (:mod:`.transcription`): multiple shooting, decision vector
``[x_0, u_0, x_1, u_1, ..., x_N]`` with x_0 fixed by its bounds, gaps ``x_{i+1} - f(x_i, u_i) = 0``,
objective scaled by 1/(lambda_max (N u_bar dt)^2).
Parameters: the target and M obstacle slots (centre and r_o + R + d_min); an unused slot has the
bounds (-inf, inf), so a changing number of circles never rebuilds a solver. Solvers exist for
M = 2, 4 and ``max_circles`` (built once, at first need or by :meth:`RNMPC.prepare`); each call
uses the smallest that holds the circles, since idle rows cost QP time. Circles that no plan can
reach within the horizon (each step moves at most u_bar*dt) are dropped first, which changes no
feasible set. Past ``max_circles`` the nearest are kept in the solver, the rest are still checked
in the answer (which may then be rejected), and an event says so.

Choices the paper leaves open, stated where they matter:

* The tightened set X_i is imposed for i = 1..N (the paper's (9d) says 1..N-1 and leaves step N
  to the terminal set): with the terminal constraint off, step N would otherwise be unconstrained.
  The obstacle constraints at step i are tightened by ``position[i]`` and the pitch bound by
  ``pitch[i]`` of the chosen reading.
* A reading whose tightened set is empty (``pitch[i] > theta_bar`` for some i; the preset's
  literal radii are 2, 44, 926, ... against pi/4) is reported as infeasible: every call returns
  status ``"infeasible"``, the safe input and an event naming the radius. Nothing is relaxed.
* Terminal constraint (22)-(23): ``"auto"`` (default) enforces it only when the terminal
  ingredients are admissible and the target is within reach of the horizon,
  ``||p - p_l|| <= N u_bar dt + epsilon``. With the preset the vehicle moves at most 20 m a step
  and N = 5, so a terminal region around a waypoint 1600 m away cannot be reached; enforcing it
  there would make every solve infeasible. (For the preset, eq23 finds no admissible epsilon, so
  "auto" never enforces it, and says so in an event.) ``"on"`` enforces it always, with eq23's
  fallback epsilon_f when the ingredients are not admissible (the event says so; "infeasible"
  when there is no epsilon_f at all); ``"off"`` never. The cone 2|z - z_l| <= |x - x_l| is
  imposed with x - x_l <= 0 as the two linear rows ``x - x_l +- 2 (z - z_l) <= 0``.

Solvers (``solver=``, :mod:`.solvers`, measured by ``benchmarks/bench_rnmpc.py``):
``"sqp_qrqp_codegen"`` (default:
CasADi ``sqpmethod`` with the ``qrqp`` active-set QP, exact Hessian convexified by eigenvalue
clipping, the whole solver generated as C, compiled and cached by :mod:`.codegen`),
``"sqp_daqp_codegen"``, ``"sqp_qrqp"``, ``"sqp_daqp"`` (CasADi's virtual machine), ``"ipopt"``,
``"fatrop"``. All are called through CasADi's zero-copy buffer interface (converting numpy
arguments costs more than the compiled solve). Every answer is checked against all constraints
(:meth:`.transcription.Transcription.check`, tolerance ``RNMPC_FEASIBILITY_TOL``) before it is used; an answer
that fails the check is never applied. The fallback chain (``fallbacks=``, :mod:`.fallback`):
``"cold"`` (the same
solver from a stop-in-place guess: a shifted warm start occasionally leads a local solver to
"locally infeasible" where a cold start succeeds), ``"ipopt_warm"`` (IPOPT from the shifted
plan), ``"ipopt_cold"`` (IPOPT from the stop-in-place guess); then, with ``soft_fallback=True``,
the least-violation answer: the same OCP with a slack s >= 0 on every obstacle row, on the
tightening margin of the pitch rows and on the terminal rows, an L1 penalty ``soft_weight *
sum(s)`` (exact: with a feasible hard problem it returns the hard answer), dynamics, x_0, input
bounds and theta_bar hard; solved by IPOPT (built once per slot count, from the warm, then the
stop-in-place guess) and re-checked (:class:`SoftReport`: the hard parts exactly, each slack
covering its row, and the true violations recomputed from the plan); then the shifted previous
plan (if it still clears every circle by the untightened distance), then the safe command of
:mod:`.safe`: pitch up at q_bar until theta_bar with the slowest surge that climbs against the
worst heave (not surge_min: a stopped vehicle sinks at w cos(theta); see :mod:`.safe` for this
deviation from the issue's "pitch-up-and-slow"). Statuses: ``"ok"`` (a checked solver answer;
``events`` name a fallback solver when one was used), ``"soft"`` (a least-violation answer, never
reported as "ok": events ``fallback:soft`` and ``soft: ...`` give each constraint's violation
and slack; :attr:`RNMPC.last_soft` holds the :class:`SoftReport`), ``"shifted_plan"``,
``"safe_stop"``, ``"infeasible"``. ``solve_time_s`` is the wall time of the whole call;
``stage`` names what produced the applied input (the solver, a fallback's name, ``"soft"``,
``"shifted_plan"``, ``"safe_stop"``, ``"infeasible"``), ``solves`` the solver calls made.

The soft fallback is off by default because it was measured not to help (preset world, RNMPC
closed loop, heave_dynamics seeds 0-5 + constant, bang_bang, sinusoid worst-case heave; with the
climbing safe command either way): without it all 9 runs complete, none collides (3 dip below
d_min); with it 6 complete, 1 collides (seed 4) and 2 never finish (bang_bang, sinusoid: t_max).
The least-violation plan under the nominal model, which has no heave, is to stop (u = 0 moves
nothing, so it eats no more margin) with the pitch left free (it drifts to -theta_bar); the real
vehicle then hovers in front of the obstacle or sinks at w cos(theta). Accepting soft answers
only while they keep the untightened distance (``soft_within_margin=True``) was worse still (5
complete, 2 collide, 2 never finish).

Work bounds (iterations, never wall-clock limits: an answer must not depend on the machine's
load). Each fallback solve runs at most the solvers' own limits (SQP 40, IPOPT 100 iterations) and
``fallback_max_iter`` where given (default :data:`DEFAULT_FALLBACK_MAX_ITER`: none); each qrqp QP
inside an SQP at most :data:`.solvers.QRQP_MAX_ITER` = 1000 (qrqp's own; degenerate QPs near an
infeasible NLP run 0.6 s in one call). The least bounds that keep the closed-loop goldens (the
preset, disturbance seeds 0 and 1) bitwise, events included, are 80 and 90; they are not the
default because qrqp 90 changes the preset's campaign scenario 2 (by 1e-11 m): a tighter bound is
a change of answers, not a refactor.
Tighter fallback bounds were measured (the preset's closed loop; ``fallback_max_iter``, with and
without ``fallback_multipliers``, the warm IPOPT start from the previous multipliers): 79 changes
the text of seed 0's rejected IPOPT answers (not its plans); 60 with multipliers keeps both seeds'
plans, not seed 0's events; 20 changes seed 1 from step 30 (its applied ``ipopt_cold`` answer
converges at IPOPT iteration 59); 10 also changes seed 0 from step 39 (its applied ``cold`` answer
converges at SQP iteration 30). On nine closed loops (preset world; heave_dynamics seeds 0-5,
constant, bang-bang, sinusoid heave) bounds 10 and 20 completed every run the default completed
(bang-bang: the default and 20 miss the last waypoint, 10 completes) with the same time below
d_min, and took 2.98 s (10) and 3.21 s (20) of controller CPU against the default's 5.68 s, the
largest call 53 ms and 126 ms against 204 ms (one run, load average 10-12 on 2 cores): IPOPT's
fallbacks are most of a mission's controller time.

The safe stop and the shifted plan are checks and copies: no solver runs (the step-1
certificate skips the solvers altogether), the rollout is Eq. (5) on scalars.

Modules: :mod:`.transcription` (the NLP and the plan check), :mod:`.solvers` (solver factory,
bounded caches, the one place a solve runs), :mod:`.fallback` (the chain), this module (the
controller: circles, parameters, warm starts, the terminal switch).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..design import Design
from ..errors import DesignError
from .base import Circle, ControlOutput, Observation
from .codegen import BufferedFunction
from .fallback import (
    DEFAULT_FALLBACKS,
    FALLBACKS,
    SoftReport,
    certified_chain,
    clip_inputs,
    fallback_limits,
    safe_plan,
    shifted_plan,
    soft_fallback,
)
from .safe import safe_command
from .solvers import (
    DEFAULT_SOLVER,
    SOLVERS,
    SQP_MAX_ITER,
    SolveLimits,
    SolverSet,
    own_max_iter,
    roller,
    soft_transcription,
    transcription,
)
from .transcription import PlanCheck, SoftTranscription, Transcription, check_plan, terminal_bounds

__all__ = [
    "RNMPC",
    "PlanCheck",
    "check_plan",
    "SOLVERS",
    "DEFAULT_SOLVER",
    "FALLBACKS",
    "DEFAULT_FALLBACKS",
    "TERMINAL_MODES",
    "DEFAULT_TERMINAL",
    "DEFAULT_MAX_CIRCLES",
    "DEFAULT_SOFT_WEIGHT",
    "DEFAULT_FALLBACK_MAX_ITER",
    "BOUNDED_WORK",
    "SoftReport",
    "SolverSet",
]

TERMINAL_MODES = ("auto", "on", "off")
DEFAULT_TERMINAL = "auto"
DEFAULT_MAX_CIRCLES = 8
#: L1 weight of the soft fallback's slacks in the scaled objective (whose gradient is O(1) per
#: metre at the preset's distances): large enough to be exact, small enough for IPOPT
DEFAULT_SOFT_WEIGHT = 1e3
#: iterations of each fallback solve beyond the solvers' own limits (SQP 40, IPOPT 100): none by
#: default, so that no trajectory changes; 80 keeps the goldens (see the module docstring)
DEFAULT_FALLBACK_MAX_ITER: int | None = None
#: a configuration with less work in every call, for a real-time loop (not the default: every
#: trajectory would change): the cold SQP and the warm IPOPT fallbacks at most 20 iterations each
#: (the IPOPT fallbacks are most of the default's tail, 30-50 ms each where they are rejected; the
#: cold IPOPT one is dropped), every qrqp QP at most 100 iterations (degenerate QPs near an
#: infeasible NLP ran 1000, ~20 ms each). Measured against the default on the campaign's admissible
#: adversarial heave families (``benchmarks/bench_sim.py --closed-loops``); dropping every fallback
#: instead lost a run the default completes (square heave of period 40 s: the last waypoint
#: missed, 6.2 s below d_min)
BOUNDED_WORK: dict[str, Any] = {
    "fallbacks": ("cold", "ipopt_warm"),
    "fallback_max_iter": 20,
    "qp_max_iter": 100,
}
_BUCKETS = (2, 4)  # slot counts with their own solver, besides max_circles


class RNMPC:
    """The RNMPC of Eq. (9): call once per control sample with an :class:`Observation`.

    Parameters
    ----------
    design : the validated design (limits, weights, horizon, vehicle radius, d_min).
    reading : "structural" (default) or "literal": which tightening radii (Lemma 1) to impose.
    terminal_constraint : "auto" (default), "on" or "off"; see the module docstring.
    solver : one of :data:`SOLVERS`; default :data:`DEFAULT_SOLVER`.
    fallbacks : the solvers tried, in order, when the first answer fails its check.
    max_circles : obstacle slots in the NLP; more reachable circles than this keeps the nearest.
    tightening : a ``TighteningRadii`` (``position``, ``pitch`` for i = 0..N) to use instead of
        ``ReadingContext(design, reading).radii`` (tests, sensitivity studies).
    terminal : terminal ingredients (``epsilon``, ``epsilon_f``, ``admissible``, ``reason``) to use
        instead of ``ReadingContext(design, reading).terminal``.
    compiler : "auto" (``$CC``, gcc, cc or clang) or None (never compile: CasADi's own evaluation).
    soft_fallback : try the least-violation problem (:class:`.transcription.SoftTranscription`, IPOPT) after
        every hard solve failed, before the shifted plan and the safe command. Off by default:
        measured on the preset scenario it does not help (see the module docstring).
    soft_weight : its L1 penalty weight (default :data:`DEFAULT_SOFT_WEIGHT`).
    soft_within_margin : use a soft answer only while its plan keeps the untightened distance
        R + r_o + d_min (it may eat the tightening margin of Lemma 1, not d_min itself);
        otherwise it is rejected with an event and the chain goes on.

    Each output's ``events`` say what happened beyond a plain solve: a compile or cache load, the
    terminal constraint switching on or off, a rejected or failed solve and the fallback used,
    circles past ``max_circles``, an infeasible tightening.
    step1_certificate : skip the solvers when :func:`.fallback.step1_infeasible` proves that no
        input keeps x_1 out of the tightened circles (no answer could pass the check; an
        ``infeasible_step1`` event says so). On by default; off: every call runs the chain.
    solvers : the :class:`.solvers.SolverSet` that runs every solve (default: a new one with
        ``compiler``); tests hand in one that fails on purpose.
    fallback_max_iter : bound every fallback solve (``cold``, ``ipopt_warm``, ``ipopt_cold``) to
        this many iterations (:class:`.solvers.SolveLimits`: a work bound, never a time limit; a
        bound at or above a solver's own limit, SQP 40, leaves it as it is). Default
        :data:`DEFAULT_FALLBACK_MAX_ITER`; None: the solvers' own limits (IPOPT 100).
    fallback_multipliers : start the bounded ``ipopt_warm`` from the previous answer's
        multipliers too (IPOPT's warm-start point, a small barrier parameter). Off by default: it
        changes the rejected fallbacks' answers (and their events) in the closed-loop golden.
    max_iter : bound the primary solve to this many iterations (None, the default: the solver's
        own, SQP 40, IPOPT 100).
    qp_max_iter : bound each QP of every qrqp SQP solve (primary and ``cold``) to this many
        iterations (None, the default: qrqp's own, :data:`.solvers.QRQP_MAX_ITER`); only for the
        ``sqp_qrqp`` solvers. :data:`BOUNDED_WORK` is a configuration that bounds every call.
    """

    def __init__(
        self,
        design: Design,
        reading: str = "structural",
        terminal_constraint: str = DEFAULT_TERMINAL,
        solver: str = DEFAULT_SOLVER,
        fallbacks: Sequence[str] = DEFAULT_FALLBACKS,
        max_circles: int = DEFAULT_MAX_CIRCLES,
        tightening: Any = None,
        terminal: Any = None,
        compiler: str | None = "auto",
        soft_fallback: bool = False,
        soft_weight: float = DEFAULT_SOFT_WEIGHT,
        soft_within_margin: bool = False,
        solvers: SolverSet | None = None,
        step1_certificate: bool = True,
        fallback_max_iter: int | None = DEFAULT_FALLBACK_MAX_ITER,
        fallback_multipliers: bool = False,
        max_iter: int | None = None,
        qp_max_iter: int | None = None,
    ) -> None:
        _validate(terminal_constraint, solver, fallbacks, max_circles, soft_weight, reading)
        for name, v in (
            ("fallback_max_iter", fallback_max_iter),
            ("max_iter", max_iter),
            ("qp_max_iter", qp_max_iter),
        ):
            if v is not None and not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise DesignError(f"RNMPC: {name} must be a positive integer or None, got {v!r}")
        if qp_max_iter is not None and not solver.startswith("sqp_qrqp"):
            raise DesignError(
                f"RNMPC: qp_max_iter bounds qrqp's QPs; solver {solver!r} has none (use an sqp_qrqp solver)"
            )
        #: the primary solve's bound (None: the solver's own limits)
        self.primary_limits: SolveLimits | None = None
        if max_iter is not None or qp_max_iter is not None:
            own = own_max_iter(solver)
            self.primary_limits = SolveLimits(max_iter or own or SQP_MAX_ITER, False, qp_max_iter)
        #: the QP bound of every qrqp SQP solve (None: qrqp's own)
        self.qp_max_iter = qp_max_iter
        #: iteration bound of each fallback solve (None: the solvers' own limits, SQP 40, IPOPT 100)
        self.fallback_max_iter = fallback_max_iter
        #: start the bounded ipopt_warm fallback from the previous answer's multipliers too
        self.fallback_multipliers = bool(fallback_multipliers)
        self.soft_fallback = bool(soft_fallback)
        self.soft_weight = float(soft_weight)
        self.soft_within_margin = bool(soft_within_margin)
        self.step1_certificate = bool(step1_certificate)
        #: the :class:`SoftReport` of the latest soft answer (None until one is used)
        self.last_soft: SoftReport | None = None
        self.design = design
        self.reading = reading
        self.terminal_mode = terminal_constraint
        self.solver = solver
        self.fallbacks = tuple(fallbacks)
        self.max_circles = max_circles
        self.compiler = compiler
        self.solvers = solvers if solvers is not None else SolverSet(compiler)
        N = design.mpc.horizon
        if tightening is None or terminal is None:
            # one context, as the checklist uses: radii and eps/eps_f computed once, consistently
            from ..theory.condition import ReadingContext

            ctx = ReadingContext(design, reading)
            tightening = ctx.radii if tightening is None else tightening
            terminal = ctx.terminal if terminal is None else terminal
        self.tightening = tightening
        self.terminal = terminal
        pos = np.asarray(tightening.position, dtype=float)
        pit = np.asarray(tightening.pitch, dtype=float)
        if pos.shape != (N + 1,) or pit.shape != (N + 1,):
            raise DesignError(
                f"RNMPC: tightening radii must have N + 1 = {N + 1} entries, got {pos.shape} and {pit.shape}"
            )
        self.position_radii = pos
        self.pitch_radii = pit
        self.infeasible_reason = self._emptiness(pos, pit)
        eps_f = getattr(terminal, "epsilon_f", None)
        eps = getattr(terminal, "epsilon", None)
        self._terminal_ok = (
            bool(getattr(terminal, "admissible", False))
            and eps_f is not None
            and eps is not None
            and math.isfinite(eps_f)
            and math.isfinite(eps)
        )
        if terminal_constraint == "on" and self.infeasible_reason is None and eps_f is None:
            self.infeasible_reason = (
                "terminal constraint (22)-(23) requested but no epsilon_f "
                f"exists: {getattr(terminal, 'reason', '')}"
            )
        self._eps = float(eps) if eps is not None else math.nan
        #: epsilon_f of (23) enforced when the terminal constraint is on (NaN: none)
        self.epsilon_f = float(eps_f) if eps_f is not None else math.nan
        lim = design.limits
        self._reach = N * lim.surge_max * design.mpc.dt
        self._rr_base = design.vehicle.collision_radius + design.mpc.safe_distance
        self._pos_max = float(np.max(pos[1:])) if N >= 1 else 0.0
        # solvers for a few slot counts: a QP with 40 idle rows costs ~40% more than one with 10
        self.buckets = tuple(sorted({min(b, max_circles) for b in _BUCKETS} | {max_circles}))
        self._trs: dict[int, Transcription] = {}
        self._soft_trs: dict[int, SoftTranscription] = {}
        self._gfuns: dict[int, BufferedFunction] = {}
        self._bucket = -1
        self._keys: dict[int, tuple] = {}
        self._roller: BufferedFunction | None = None
        self.reset()

    # ---- protocol
    def reset(self) -> None:
        """Forget the previous plan (the next call starts cold)."""
        self._prev_inputs: np.ndarray | None = None
        #: multipliers of the previous primary answer (warm start of the next primary solve)
        self.lam_x: np.ndarray | None = None
        self.lam_g: np.ndarray | None = None
        self._shift = 0
        self._terminal_on: bool | None = None

    def __call__(self, obs: Observation) -> ControlOutput:
        t0 = time.perf_counter()
        x0 = np.asarray(obs.state, dtype=float).reshape(3)
        events: list[str] = []
        if self.infeasible_reason is not None:
            plan, inputs = safe_plan(self.design, x0)
            events.append(f"infeasible: {self.infeasible_reason}")
            return ControlOutput.of(t0, plan, inputs, "infeasible", "infeasible", events)
        tgt = np.asarray(obs.target, dtype=float).reshape(3)
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(tgt))):
            # nothing to optimise from: the safe command at the measured pitch (if it is finite,
            # else hold the pitch at the slowest surge), held over the horizon
            N = self.design.mpc.horizon
            inputs = np.tile(safe_command(self.design, float(x0[2])), (N, 1))
            plan = np.tile(x0, (N + 1, 1))
            events.append(
                f"invalid_observation: state {x0.tolist()} / target {tgt.tolist()} not finite; safe command"
            )
            return ControlOutput.of(t0, plan, inputs, "safe_stop", "safe_stop", events)
        circles = obs.circles
        bad = [
            c
            for c in circles
            if not (math.isfinite(c.x) and math.isfinite(c.z) and c.radius >= 0 and math.isfinite(c.radius))
        ]
        if bad:
            events.append(
                f"invalid_circles: dropped {len(bad)} with a non-finite centre or "
                f"a negative or non-finite radius, e.g. {bad[0]}"
            )
            circles = tuple(c for c in circles if c not in bad)
        return self._solve_or_fall_back(t0, x0, tgt, circles, events)

    def _solve_or_fall_back(
        self, t0: float, x0: np.ndarray, tgt: np.ndarray, circles: tuple[Circle, ...], events: list[str]
    ) -> ControlOutput:
        relevant, extra = self._select_circles(x0, circles, events)
        M = next(b for b in self.buckets if b >= len(relevant))
        if M != self._bucket:  # multipliers belong to one slot count
            self.lam_x = self.lam_g = None
            self._bucket = M
        tr = self._transcription(M)
        # first use compiles (or loads)
        self.solvers.function(self.solver, tr, self.config_key(M), self.primary_limits)
        events += self.solvers.take_notes()
        p, lbg, ubg = self._parameters(tr, x0, tgt, relevant)
        terminal_on = self._terminal_decision(x0, tgt, events)
        if terminal_on:
            lbg[tr.ig_term], ubg[tr.ig_term] = terminal_bounds(self.design, self.epsilon_f)
        ans, solves, spent = certified_chain(
            self, tr, M, x0, p, lbg, ubg, terminal_on, relevant, extra, events
        )

        def out(u_plan: np.ndarray, u_in: np.ndarray, status: str, stage: str) -> ControlOutput:
            return ControlOutput.of(t0, u_plan, u_in, status, stage, events, solves, spent)

        if ans is not None:
            plan, inputs = tr.unpack(ans.w)
            inputs = clip_inputs(inputs, self.design.limits)
            self._prev_inputs = inputs
            self.lam_x, self.lam_g = ans.lam_x, ans.lam_g
            self._shift = 0
            return out(plan, inputs, "ok", ans.stage)
        if self.soft_fallback:
            soft = soft_fallback(self, tr, M, x0, p, lbg, terminal_on, circles, events)
            if soft is not None:
                plan, inputs, rep = soft
                self._prev_inputs = inputs
                self.lam_x = self.lam_g = None
                self._shift = 0
                self.last_soft = rep
                events += ["fallback:soft", "soft: least-violation answer, " + rep.describe()]
                return out(plan, inputs, "soft", "soft")
        shifted = shifted_plan(self.design, self._prev_inputs, self._shift, x0, circles)
        if shifted is not None:
            plan, inputs = shifted
            self._shift += 1
            self._prev_inputs = inputs
            self.lam_x = self.lam_g = None
            events.append("fallback:shifted_plan")
            return out(plan, inputs, "shifted_plan", "shifted_plan")
        plan, inputs = safe_plan(self.design, x0)
        terminal_state = self._terminal_on
        self.reset()
        self._terminal_on = terminal_state
        events.append("fallback:safe_stop")
        return out(plan, inputs, "safe_stop", "safe_stop")

    # ---- pieces
    def _emptiness(self, pos: np.ndarray, pit: np.ndarray) -> str | None:
        theta_bar = self.design.limits.pitch_max
        N = self.design.mpc.horizon
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(pit))):
            return f"{self.reading} tightening radii are not finite: position {pos}, pitch {pit}"
        for i in range(1, N + 1):
            if pit[i] > theta_bar:
                return (
                    f"{self.reading} reading: tightened pitch set X_{i} is empty "
                    f"(radius {pit[i]:.6g} > theta_bar = {theta_bar:.6g} rad)"
                )
        return None

    def prepare(self) -> tuple[str, ...]:
        """Build (compile or load) the primary solver for every slot count now, not at first need;
        returns the notes (what was compiled, loaded or fell back)."""
        if self.infeasible_reason is not None:
            return ()
        for M in self.buckets:
            tr, key = self._transcription(M), self.config_key(M)
            self.solvers.function(self.solver, tr, key, self.primary_limits)
            cold = fallback_limits(self, self.solver)
            if cold is not None and "cold" in self.fallbacks:
                # the bounded cold fallback is its own generated solver
                self.solvers.function(self.solver, tr, key, cold)
        return tuple(self.solvers.take_notes())

    def _transcription(self, M: int) -> Transcription:
        tr = self._trs.get(M)
        if tr is None:
            tr = transcription(
                self.config_key(M),
                lambda: Transcription(
                    self.design, self.position_radii, self.pitch_radii, M, self._objective_scale()
                ),
            )
            self._trs[M] = tr
            self._gfuns[M] = BufferedFunction.of(tr.gfun)
        return tr

    def gfun(self, M: int) -> BufferedFunction:
        """The constraint function g(w, p) of the hard transcription with M slots (buffered)."""
        self._transcription(M)
        return self._gfuns[M]

    def soft_problem(self, M: int) -> SoftTranscription:
        """The soft transcription with M slots (built once per configuration)."""
        st = self._soft_trs.get(M)
        if st is None:
            st = soft_transcription(
                self.config_key(M) + (self.soft_weight,),
                lambda: SoftTranscription(
                    self.design,
                    self.position_radii,
                    self.pitch_radii,
                    M,
                    self._objective_scale(),
                    self.soft_weight,
                ),
            )
            self._soft_trs[M] = st
        return st

    def _objective_scale(self) -> float:
        d = self.design
        return 1.0 / (
            max(np.linalg.eigvalsh(np.array(d.mpc.P)).max(), np.linalg.eigvalsh(np.array(d.mpc.Q)).max())
            * max(self._reach, 1.0) ** 2
        )

    def config_key(self, M: int) -> tuple:
        """What a transcription and its solvers depend on (the cache key; built once per M)."""
        key = self._keys.get(M)
        if key is None:
            d = self.design
            key = (
                repr(d.mpc),
                repr(d.limits),
                repr(d.terminal),
                tuple(self.position_radii),
                tuple(self.pitch_radii),
                M,
            )
            self._keys[M] = key
        return key

    def _select_circles(self, x0, circles, events):
        """The circles that can bind within the horizon, nearest first; those past max_circles."""
        M = self.max_circles
        relevant = []
        for c in circles:
            rr = c.radius + self._rr_base
            gap = math.hypot(x0[0] - c.x, x0[1] - c.z) - rr - self._pos_max
            # a plan moves at most N u_bar dt: a circle farther than that cannot bind (the check
            # of the answer confirms it, since it bounds the dynamics and the surge)
            if gap <= self._reach + 1.0:
                relevant.append((gap, c, rr))
        relevant.sort(key=lambda t: t[0])
        extra: tuple[Circle, ...] = ()
        if len(relevant) > M:
            events.append(
                f"circle_slots_full: {len(relevant)} reachable circles, the nearest "
                f"{M} constrain the solver, the rest only the check of its answer; "
                "raise max_circles to constrain all"
            )
            extra = tuple(c for _, c, _ in relevant[M:])
            relevant = relevant[:M]
        return relevant, extra

    def _parameters(self, tr, x0, tgt, relevant):
        M, n = tr.M, len(relevant)
        p = np.empty(3 + 3 * M)
        p[0:3] = tgt
        slots = p[3:].reshape(M, 3)  # a view: slot m is p[3 + 3m : 6 + 3m]
        lbg, ubg = tr.lbg.copy(), tr.ubg.copy()
        if n:
            slots[:n] = [(c.x, c.z, rr) for _, c, rr in relevant]
            lbg[tr.ig_obs[:, :n]] = 0.0
        # an unused slot: far away, and its rows are free (-inf, inf)
        slots[n:] = (x0[0] + 1e5, x0[1], 0.0)
        return p, lbg, ubg

    def _terminal_decision(self, x0, tgt, events) -> bool:
        if self.terminal_mode == "off":
            on, why = False, "terminal_constraint='off'"
        elif self.terminal_mode == "on":
            on, why = True, "terminal_constraint='on'"
            if not self._terminal_ok:
                why += f"; the ingredients are not admissible: {getattr(self.terminal, 'reason', '')}"
        elif not self._terminal_ok:
            on, why = False, f"not admissible: {getattr(self.terminal, 'reason', '')}"
        else:
            dist = math.hypot(x0[0] - tgt[0], x0[1] - tgt[1])
            on = dist <= self._reach + self._eps
            why = f"target {dist:.1f} m away, horizon reach {self._reach:.1f} m + epsilon {self._eps:.3g} m"
        if on != self._terminal_on:
            events.append(f"terminal_constraint:{'on' if on else 'off'} ({why})")
            self._terminal_on = on
        return on

    def warm_guess(self, tr: Transcription, x0: np.ndarray) -> np.ndarray:
        """The previous plan shifted by one step, re-rolled from x0 (dynamically consistent)."""
        N = self.design.mpc.horizon
        if self._prev_inputs is not None:
            prev = self._prev_inputs
            u = np.empty((N, 2))
            u[:-1] = prev[1:]
            u[-1] = prev[-1]
        else:
            lim = self.design.limits
            u = np.tile([lim.surge_max, 0.0], (N, 1))
        return tr.pack(self._roll(x0, u), u)

    def stop_guess(self, tr: Transcription, x0: np.ndarray) -> np.ndarray:
        N = self.design.mpc.horizon
        u = np.tile([self.design.limits.surge_min, 0.0], (N, 1))
        return tr.pack(self._roll(x0, u), u)

    def _roll(self, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        # one CasADi call for the N-step nominal rollout of Eq. (6)
        if self._roller is None:
            N = self.design.mpc.horizon
            self._roller = BufferedFunction.of(roller(self.design.mpc.dt, N))
        (xs,), _ = self._roller(x0, inputs)  # column-major: inputs (N, 2) row-major = (2, N) cols
        out = np.empty((xs.size // 3 + 1, 3))
        out[0] = x0
        out[1:] = xs.reshape(-1, 3)
        return out


def _validate(
    terminal_constraint: str,
    solver: str,
    fallbacks: Sequence[str],
    max_circles: int,
    soft_weight: float,
    reading: str,
) -> None:
    if reading not in ("structural", "literal"):
        raise DesignError(f"RNMPC: reading must be 'structural' or 'literal', got {reading!r}")
    if terminal_constraint not in TERMINAL_MODES:
        raise DesignError(
            f"RNMPC: terminal_constraint must be one of {TERMINAL_MODES}, got {terminal_constraint!r}"
        )
    if solver not in SOLVERS:
        raise DesignError(f"RNMPC: solver must be one of {SOLVERS}, got {solver!r}")
    bad = [f for f in fallbacks if f not in FALLBACKS]
    if bad:
        raise DesignError(f"RNMPC: unknown fallback(s) {bad}; choose from {FALLBACKS}")
    if not (isinstance(max_circles, int) and max_circles >= 1):
        raise DesignError(f"RNMPC: max_circles must be a positive integer, got {max_circles!r}")
    if not (soft_weight > 0 and math.isfinite(soft_weight)):
        raise DesignError(f"RNMPC: soft_weight must be a finite number > 0, got {soft_weight!r}")
