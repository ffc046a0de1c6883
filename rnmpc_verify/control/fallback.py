"""The fallback chain of the RNMPC (Eq. 9): what is applied when the primary solve's answer fails its check.

Order: the primary solver from the shifted warm start; then ``fallbacks`` (``"cold"``: the same
solver from a stop-in-place guess; ``"ipopt_warm"``, ``"ipopt_cold"``); then, with
``soft_fallback``, the least-violation answer (:class:`SoftReport`); then the shifted previous
plan (while it clears every circle by the untightened distance R + r_o + d_min); then the safe
command of :mod:`.safe`. Every solver answer is checked against all constraints before use
(:meth:`.transcription.Transcription.check`, tolerance ``RNMPC_FEASIBILITY_TOL``); an answer that
fails its check is never applied. Each fallback solve is bounded in iterations (the controller's
``fallback_max_iter``, :class:`.solvers.SolveLimits`), never in time; the shifted plan and the
safe command are a copy, a rollout and a check, no solve.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..model import nominal_numpy
from ..settings import RNMPC_FEASIBILITY_TOL
from .base import Circle
from .codegen import BufferedFunction
from .safe import safe_command
from .solvers import SQP_MAX_ITER, SolveLimits, own_max_iter
from .transcription import SoftTranscription, Transcription, check_plan, terminal_bounds

if TYPE_CHECKING:
    from .pathfollow import PathFollowingRNMPC
    from .pathfollow_ocp import PathTranscription
    from .rnmpc import RNMPC

__all__ = [
    "certified_chain",
    "FALLBACKS",
    "DEFAULT_FALLBACKS",
    "FALLBACK_STAGES",
    "SoftReport",
    "Answer",
    "hard_chain",
    "fallback_limits",
    "soft_fallback",
    "shifted_plan",
    "safe_plan",
    "clip_inputs",
    "STEP1_MARGIN",
    "step1_infeasible",
]

FALLBACKS = ("cold", "ipopt_warm", "ipopt_cold")
DEFAULT_FALLBACKS = ("cold", "ipopt_warm", "ipopt_cold")
#: every ``ControlOutput.stage`` that is not the primary solver's own answer
FALLBACK_STAGES = (*FALLBACKS, "soft", "shifted_plan", "safe_stop", "infeasible")


#: a step-1 certificate needs every input to violate some row by more than this [m]; far above
#: the check's tolerances (RNMPC_FEASIBILITY_TOL on x_0, the dynamics, the rows and the bounds)
STEP1_MARGIN = 1e-3


def step1_infeasible(
    design: Any, x0: np.ndarray, circles: Sequence[tuple[float, float, float]], position1: float
) -> str | None:
    """A certificate that no input passes the check: every u_0 puts x_1 inside a tightened circle.

    Under the forward-Euler map of Eq. (5) the position of x_1 = f(x_0, u_0) is affine in the
    surge alone, p(u) = p_0 + u v (checked numerically here; no certificate otherwise), so the
    step-1 obstacle rows of (31), sqrt(|p - p_o|^2 + 1e-9) >= rr + position[1], fail for u in an
    open interval per circle (the roots of a quadratic). When those intervals, each shrunk by
    1e-9 m/s, cover [u_min - STEP1_MARGIN, u_bar + STEP1_MARGIN] with the rows violated by more
    than STEP1_MARGIN, every plan breaks (31) at i = 1 and no solver answer can pass the check.
    ``circles``: (x, z, rr) with rr = r_o + R + d_min. Returns the reason, or None.
    """
    lim, dt = design.limits, design.mpc.dt
    # necessary: p(u_min - margin), within (|u_min| + margin) |v| <= 2 dt (|u_min| + margin) of
    # x_0 (|v| = dt for Eq. 5), lies in a circle; a cheap pre-test (skipping it only costs speed)
    near = 2.0 * dt * (abs(lim.surge_min) + STEP1_MARGIN) + position1
    if not any(math.hypot(x0[0] - cx, x0[1] - cz) < rr + near for cx, cz, rr in circles):
        return None
    # one evaluation of Eq. (5) at the three surges (row by row the same numbers as three calls)
    p0, p1, pu = nominal_numpy(x0, np.array([[0.0, 0.0], [1.0, 0.0], [lim.surge_max, 0.0]]), dt)[:, :2]
    v = p1 - p0
    if not np.all(np.abs(pu - (p0 + lim.surge_max * v)) <= 1e-9 * (1.0 + np.abs(pu))):
        return None  # not affine in u: no certificate
    vv = float(v @ v)
    ivs = []
    for cx, cz, rr in circles:
        rho2 = (rr + position1 - STEP1_MARGIN) ** 2 - 1e-9
        if not (rr + position1 - STEP1_MARGIN > 0 and rho2 > 0):
            continue
        w = p0 - np.array([cx, cz])
        b, c = float(v @ w), float(w @ w) - rho2
        if vv == 0.0:
            if c < 0:
                ivs.append((-math.inf, math.inf))
            continue
        disc = b * b - vv * c
        if disc > 0:
            r = math.sqrt(disc)
            ivs.append(((-b - r) / vv + 1e-9, (-b + r) / vv - 1e-9))
    lo, hi = lim.surge_min - STEP1_MARGIN, lim.surge_max + STEP1_MARGIN
    cur = lo
    while True:  # sweep: the point cur must lie strictly inside some interval
        ends = [bb for aa, bb in ivs if aa < cur]
        reach = max(ends, default=-math.inf)
        if not (reach > cur):
            return None
        if reach > hi:
            return (
                f"every surge in [{lim.surge_min:g}, {lim.surge_max:g}] m/s puts x_1 inside a "
                f"tightened circle (31) by more than {STEP1_MARGIN:g} m"
            )
        cur = reach


@dataclass(frozen=True, eq=False)
class Answer:
    """A checked solver answer of the hard chain."""

    w: np.ndarray
    lam_x: np.ndarray | None  # multipliers, kept only for the primary solver's own problem
    lam_g: np.ndarray | None
    stage: str  # the chain stage that produced it
    solves: int  # solver calls made for it (with the failed ones before)
    solve_s: float  # their summed wall time [s]


def certified_chain(
    ctl: RNMPC | PathFollowingRNMPC,
    tr: Transcription | PathTranscription,
    M: int,
    x0: np.ndarray,
    p: np.ndarray,
    lbg: np.ndarray,
    ubg: np.ndarray,
    terminal_on: bool,
    relevant: Sequence[tuple[Any, Circle, float]],
    extra: Sequence[Circle],
    events: list[str],
) -> tuple[Answer | None, int, float]:
    """x_0 fixed in the bounds, then :func:`hard_chain`, unless :func:`step1_infeasible` proves that
    no answer could pass the check (then no solver is called and the event says why)."""
    lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
    lbx[tr.ix[0]] = x0
    ubx[tr.ix[0]] = x0
    rr_base = ctl.design.vehicle.collision_radius + ctl.design.mpc.safe_distance
    checked = [(c.x, c.z, rr) for _, c, rr in relevant] + [(c.x, c.z, c.radius + rr_base) for c in extra]
    why = None
    if ctl.step1_certificate:
        why = step1_infeasible(ctl.design, x0, checked, float(ctl.position_radii[1]))
    if why is not None:
        events.append(f"infeasible_step1: {why}; solvers skipped")
        return None, 0, 0.0
    return hard_chain(ctl, tr, M, x0, p, lbx, ubx, lbg, ubg, terminal_on, extra, events)


def fallback_limits(ctl: Any, kind: str, warm: bool = False) -> SolveLimits | None:
    """The bound of a fallback solve of ``kind``: the controller's ``fallback_max_iter`` (else the
    solver's own limit) with its ``qp_max_iter``; None when it sets neither."""
    bound: int | None = getattr(ctl, "fallback_max_iter", None)
    qp: int | None = getattr(ctl, "qp_max_iter", None)
    if bound is None and qp is None:
        return None
    return SolveLimits(bound if bound is not None else own_max_iter(kind) or SQP_MAX_ITER, warm, qp)


def hard_chain(
    ctl: RNMPC | PathFollowingRNMPC,
    tr: Transcription | PathTranscription,
    M: int,
    x0: np.ndarray,
    p: np.ndarray,
    lbx: np.ndarray,
    ubx: np.ndarray,
    lbg: np.ndarray,
    ubg: np.ndarray,
    terminal_on: bool,
    extra: Sequence[Circle],
    events: list[str],
) -> tuple[Answer | None, int, float]:
    """The primary solver, then each of ``ctl.fallbacks``, until one answer passes the check.

    Returns (answer or None, solver calls made, their wall time); an event per failed or rejected
    try and ``fallback:STAGE`` when a fallback's answer is used.
    """
    key = ctl.config_key(M)
    solves, spent = 0, 0.0
    # None: each fallback runs to its solver's own iteration limit (the default)
    bound: int | None = getattr(ctl, "fallback_max_iter", None)
    # the primary's own bound (None: the solver's own)
    primary: SolveLimits | None = getattr(ctl, "primary_limits", None)
    for k, stage in enumerate((ctl.solver, *ctl.fallbacks)):
        cold = stage in ("cold", "ipopt_cold")
        # ctl and tr come in pairs (each controller passes its own transcription), which a union
        # type cannot say
        w0 = ctl.stop_guess(tr, x0) if cold else ctl.warm_guess(tr, x0)  # type: ignore[arg-type]
        first = k == 0
        kind = ctl.solver if stage == "cold" else ("ipopt" if stage.startswith("ipopt") else stage)
        lam_x, lam_g = (ctl.lam_x, ctl.lam_g) if first else (None, None)
        limits: tuple[SolveLimits, ...] = ()  # passed only when set (solver sets with no limits)
        if first and primary is not None:
            limits = (primary,)
        elif not first:
            # with fallback_multipliers the bounded warm IPOPT fallback also starts from the previous
            # answer's multipliers (same problem, same slot count: they are reset with the bucket)
            mult = getattr(ctl, "fallback_multipliers", False)
            warm = bound is not None and mult and stage == "ipopt_warm" and ctl.lam_x is not None
            if warm:
                lam_x, lam_g = ctl.lam_x, ctl.lam_g
            lim = fallback_limits(ctl, kind, warm)
            limits = (lim,) if lim is not None else ()
        sol = ctl.solvers.solve(stage, kind, tr, key, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g, *limits)
        solves, spent = solves + 1, spent + sol.time_s
        if sol.w is None or not np.all(np.isfinite(sol.w)):
            events.append(f"solve_failed:{stage}: solver returned non-finite values")
            continue
        chk = tr.check(ctl.gfun(M), sol.w, p, lbx, ubx, lbg, ubg, x0, terminal_on, RNMPC_FEASIBILITY_TOL)
        if chk.ok and extra:
            plan, inputs = tr.unpack(sol.w)
            chk = check_plan(ctl.design, plan, inputs, x0, extra, ctl.position_radii, ctl.pitch_radii)
        if not chk.ok:
            name, val = chk.worst()
            events.append(f"solve_rejected:{stage}: {name} violated by {val:.3g}")
            continue
        if k > 0:
            events.append(f"fallback:{stage}")
        keep = kind == ctl.solver  # multipliers of the primary solver's own problem
        return (
            Answer(sol.w, sol.lam_x if keep else None, sol.lam_g if keep else None, stage, solves, spent),
            solves,
            spent,
        )
    return None, solves, spent


@dataclass(frozen=True)
class SoftReport:
    """What a least-violation (soft) answer violates, checked on the plan, and its slacks.

    Violations are re-computed from the plan against the hard constraints (tightened, in their
    units: m, rad; terminal in the units of its rows), over every circle (also those past the
    solver's slots); slacks are the solver's own values. ``ok`` is False when the hard parts
    (x_0, dynamics, input bounds) fail or a slack does not cover its violation: such an answer
    is never applied.
    """

    obstacle: float  # worst tightened obstacle-distance violation [m]
    pitch: float  # worst tightened pitch violation [rad]
    terminal: float  # worst terminal-row violation (0 when not enforced)
    obstacle_untightened: float  # worst violation of ||p - p_o|| >= R + r_o + d_min alone [m]
    slack_obstacle: float  # largest obstacle slack [m]
    slack_pitch: float  # largest pitch slack [rad]
    slack_terminal: float  # largest terminal slack
    slack_sum: float  # sum of all slacks (the L1 penalty's argument)
    initial: float  # |x_hat(k|k) - x_k|
    dynamics: float  # max gap violation
    inputs: float  # max input-bound violation (before any clipping)
    weight: float  # penalty weight
    ok: bool
    reason: str  # why not ok ("" when ok)

    def describe(self) -> str:
        return (
            f"violates obstacle {self.obstacle:.3g} m (untightened {self.obstacle_untightened:.3g} m), "
            f"pitch {self.pitch:.3g} rad, terminal {self.terminal:.3g}; slacks max obstacle "
            f"{self.slack_obstacle:.3g}, pitch {self.slack_pitch:.3g}, terminal "
            f"{self.slack_terminal:.3g}, sum {self.slack_sum:.3g} (L1 weight {self.weight:g})"
        )


def soft_fallback(
    ctl: RNMPC,
    tr: Transcription,
    M: int,
    x0: np.ndarray,
    p: np.ndarray,
    lbg_hard: np.ndarray,
    terminal_on: bool,
    circles: Sequence[Circle],
    events: list[str],
) -> tuple[np.ndarray, np.ndarray, SoftReport] | None:
    """The least-violation answer (IPOPT, warm then cold guess), checked; (plan, inputs,
    report) or None with an event per rejected try."""
    st = ctl.soft_problem(M)
    key = ctl.config_key(M) + ("soft", ctl.soft_weight)
    lbx, ubx = st.lbx.copy(), st.ubx.copy()
    lbx[st.ix[0]] = x0
    ubx[st.ix[0]] = x0
    lbg, ubg = st.lbg.copy(), st.ubg.copy()
    lbg[st.ig_obs] = lbg_hard[tr.ig_obs]  # used slots: 0, idle slots: -inf
    if terminal_on:
        lo, hi = terminal_bounds(ctl.design, ctl.epsilon_f)
        ubg[st.ig_term_hi], lbg[st.ig_term_lo] = hi, lo
    for how, guess in (("warm", ctl.warm_guess(tr, x0)), ("cold", ctl.stop_guess(tr, x0))):
        w0 = st.guess(guess, p, lbg, ubg)
        sol = ctl.solvers.solve(f"soft:{how}", "ipopt", st, key, w0, p, lbx, ubx, lbg, ubg, None, None)
        if sol.w is None:
            events.append(f"soft_failed:{how}: {sol.failure}")
            continue
        rep = _soft_check(ctl, st, sol.w, p, lbx, ubx, lbg, ubg, x0, circles, terminal_on)
        if rep.ok:
            plan, inputs = sol.w[st.ix], clip_inputs(sol.w[st.iu], ctl.design.limits)
            return plan, inputs, rep
        events.append(f"soft_rejected:{how}: {rep.reason}")
    return None


def _soft_check(
    ctl: RNMPC,
    st: SoftTranscription,
    w: np.ndarray,
    p: np.ndarray,
    lbx: np.ndarray,
    ubx: np.ndarray,
    lbg: np.ndarray,
    ubg: np.ndarray,
    x0: np.ndarray,
    circles: Sequence[Circle],
    terminal_on: bool,
) -> SoftReport:
    """Re-check a soft answer: hard parts exactly (x_0, dynamics, input bounds), every soft row
    covered by its slack, and the true violations of the hard constraints from the plan."""
    tol = RNMPC_FEASIBILITY_TOL
    nan = math.nan
    if not np.all(np.isfinite(w)):
        return SoftReport(
            obstacle=nan,
            pitch=nan,
            terminal=nan,
            obstacle_untightened=nan,
            slack_obstacle=nan,
            slack_pitch=nan,
            slack_terminal=nan,
            slack_sum=nan,
            initial=nan,
            dynamics=nan,
            inputs=nan,
            weight=ctl.soft_weight,
            ok=False,
            reason="non-finite answer",
        )
    (g,), _ = BufferedFunction.of(st.gfun)(w, p)
    N = st.N
    plan, inputs = w[st.ix], w[st.iu]
    initial = float(np.max(np.abs(plan[0] - x0)))
    dynamics = float(np.max(np.abs(g[: 3 * N])))
    out = np.maximum(lbx - w, w - ubx)
    inp = float(max(0.0, np.max(out[st.iu])))
    bounds = float(max(0.0, np.max(out)))  # slacks >= 0 and |theta| <= theta_bar too
    rows = float(max(0.0, np.max(np.maximum(lbg - g, g - ubg)[3 * N :])))
    s_obs, s_pit, s_term = st.slacks(w)
    eps_f = ctl.epsilon_f if terminal_on else None
    chk = check_plan(
        ctl.design,
        plan,
        inputs,
        x0,
        circles,
        ctl.position_radii,
        ctl.pitch_radii,
        target=p[0:3],
        epsilon_f=eps_f,
        tol=tol,
    )
    zeros = np.zeros(N + 1)
    raw = check_plan(ctl.design, plan, inputs, x0, circles, zeros, zeros, tol=tol)
    why = []
    if initial > tol or dynamics > tol:
        why.append(f"x_0/dynamics violated by {max(initial, dynamics):.3g}")
    if inp > tol:
        why.append(f"input bounds violated by {inp:.3g}")
    if bounds > tol:
        why.append(f"slack or pitch bounds violated by {bounds:.3g}")
    if rows > tol:
        why.append(f"a soft row is not covered by its slack (by {rows:.3g})")
    if ctl.soft_within_margin and raw.obstacle > tol:
        why.append(f"it eats past the tightening margin: R + r_o + d_min violated by {raw.obstacle:.3g} m")
    return SoftReport(
        obstacle=chk.obstacle,
        pitch=chk.pitch,
        terminal=chk.terminal,
        obstacle_untightened=raw.obstacle,
        # IPOPT's interior answer sits ~1e-8 inside s >= 0: reported clipped at 0
        slack_obstacle=max(0.0, float(np.max(s_obs))) if s_obs.size else 0.0,
        slack_pitch=max(0.0, float(np.max(s_pit))) if s_pit.size else 0.0,
        slack_terminal=max(0.0, float(np.max(s_term))),
        slack_sum=float(np.sum(np.maximum(w[st.n_core :], 0.0))),
        initial=initial,
        dynamics=dynamics,
        inputs=inp,
        weight=ctl.soft_weight,
        ok=not why,
        reason="; ".join(why),
    )


@cache
def _nominal_step() -> Callable[..., Any]:
    """Eq. (5) for one state and input as scalars: ``model.nominal_map`` lambdified with numpy,
    as :func:`~rnmpc_verify.model.nominal_numpy` evaluates it (the same numbers), without its
    array packing (which costs several times the arithmetic for a single state)."""
    import sympy as sp

    from .. import model

    return sp.lambdify((*model.X_SYM, *model.U_SYM, model.DT_SYM), list(model.nominal_map()), modules="numpy")


def _roll_out(design: Any, x0: np.ndarray, head: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The inputs ``head`` (rows), then the safe command from each rolled state, on Eq. (5)."""
    N, dt = design.mpc.horizon, design.mpc.dt
    step = _nominal_step()
    n = 0 if head is None else head.shape[0]
    plan = np.empty((N + 1, 3))
    inputs = np.empty((N, 2))
    plan[0] = x0
    x, z, th = (float(v) for v in x0)
    for i in range(N):
        if i < n:
            inputs[i] = head[i]  # type: ignore[index]
        else:
            inputs[i] = safe_command(design, th)
        u, q = inputs[i].tolist()
        x, z, th = (float(v) for v in step(x, z, th, u, q, dt))
        plan[i + 1] = (x, z, th)
    return plan, inputs


def shifted_plan(
    design: Any, prev_inputs: np.ndarray | None, shift: int, x0: np.ndarray, circles: Sequence[Circle]
) -> tuple[np.ndarray, np.ndarray] | None:
    """The previous plan's remaining inputs, re-rolled from x0, padded with the safe command;
    used only while it clears every circle by the untightened distance and the pitch bound.
    A copy and a check: no solver runs."""
    if prev_inputs is None or shift + 1 >= design.mpc.horizon:
        return None
    plan, inputs = _roll_out(design, x0, clip_inputs(prev_inputs[1:], design.limits))
    zeros = np.zeros(design.mpc.horizon + 1)
    chk = check_plan(design, plan, inputs, x0, circles, zeros, zeros)
    return (plan, inputs) if chk.ok else None


def safe_plan(design: Any, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`.safe.safe_command` (pitch up at q_bar until theta_bar, the slowest surge that
    climbs against the worst heave) at each step, rolled out on the nominal model; no solver runs."""
    return _roll_out(design, x0, None)


def clip_inputs(inputs: np.ndarray, lim: Any) -> np.ndarray:
    """Inputs clipped into U (14): a checked answer may sit within the tolerance outside it."""
    out = np.array(inputs, dtype=float, copy=True)
    out[:, 0] = np.clip(out[:, 0], lim.surge_min, lim.surge_max)
    out[:, 1] = np.clip(out[:, 1], -lim.pitch_rate_max, lim.pitch_rate_max)
    return out
