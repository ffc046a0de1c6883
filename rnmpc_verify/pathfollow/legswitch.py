"""The leg switch: the terminal set of leg l, met at the switching point, lies in the feasible
region of leg l+1 (the OCP of leg l+1 has a feasible plan from every such state).

Let Delta = theta_{l+1} - theta_l, T_l the terminal set in leg l's frame, s_sw < 0 the switching
point (along-track, before waypoint l) and W = (u_bar + w_bar) dt. The claims speak of every state
with xi in T_l and s in the window [s_sw, s_sw + W]; in leg l+1's frame
(:func:`.dynamics.switch_map`), e' = e cos Delta + s sin Delta, psi' = psi - Delta. They assume
nothing of the closed loop: the switching rule (:mod:`.switchrule`) switches on these claims only
where it has checked both facts in the loop (the first sample with s >= s_sw lies in the window,
since s advances at most W a step; the state there need not be in T_l, and then the rule does
not rest on these claims).

=================================  ===============================================  ===========
symbol                              meaning                                          code
=================================  ===============================================  ===========
sigma in [0, 1]                     where in the window: s = s_sw + sigma (u_bar + w_bar) dt
candidate plan                      u = u_r; q_k the saturated law sat(K xi'_k), written  :func:`candidate`
                                    per step as +-q_bar, K xi or the clip (nominal)
entry step m                        m <= N, xi'_m in T ~ D                          :class:`SwitchPlan`
corridor                            |e'_k| <= e_bar - r_k, k = 1..m                    in ``objective``
pitch                               |theta_{l+1} + psi'_k| <= theta_bar, k = 1..m, k < N  in ``objective``
rate                                |K xi'_k| <= q_bar on the "K" steps               in ``objective``
terminal                            xi'_m + (+-gamma, 0) in T (xi'_m in T ~ D)          in ``objective``
=================================  ===============================================  ===========

gamma is the vehicle's one-step error (:func:`.dynamics.gamma`: heave plus the held-input term of
the sampled plant), the same D as the terminal claims.

From step m on the plan is the terminal law inside T ~ D, which keeps it there, admissible and
inside X_{N-1} (the certified invariance, rate, pitch claims and T in X_{N-1} of
:func:`.conditions.recursive_feasibility`). The clip is written only on the steps where the law
saturates on part of the sampled set: a step saturated everywhere holds +-q_bar (an admissible
input whatever the state), a step saturated nowhere is the law with its rate claim. So every claim
stays a short expression (the clip (|v + b| - |v - b|)/2 on every step repeats v twice per step
and grows geometrically with N: over 10^6 characters at N = 5).

One ForallProblem per constraint of the plan and consecutive pair, each normalised
(g / bound - 1), over (e, psi, sigma) with xi in T_l: all certified means the candidate plan is
feasible for every state the switch can meet, so leg l+1's RNMPC starts feasible and recursive
feasibility carries on. (s_sw and the modes) are chosen by sampling (deterministic seeds); only the
certificates make the claim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from ..certify.problem import ForallProblem
from ..design import Design
from .certificates import rational
from .dynamics import gamma as vehicle_gamma
from .dynamics import gamma_exact
from .synthesis import TerminalIngredients

__all__ = ["leg_pitches_exact", "SwitchPlan", "plan_switch", "switch_problems", "candidate", "SIGMA"]

SIGMA = sp.Symbol("sigma", real=True)
_E, _PSI = sp.symbols("e psi", real=True)


def leg_pitches_exact(design: Design) -> tuple[sp.Expr, ...]:
    """theta_l of Eq. (1) for every leg (not deduplicated), exact."""
    raw = design.raw["mission"]
    pts = [raw["start"][:2], *raw["waypoints"]]
    return tuple(
        -sp.atan((rational(z1) - rational(z0)) / (rational(x1) - rational(x0)))
        for (x0, z0), (x1, z1) in zip(pts, pts[1:], strict=False)
    )


def _sample_terminal(pt: np.ndarray, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    z = rng.normal(size=(n, 2))
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    # boundary points too: the worst cases sit there
    r = np.sqrt(rng.uniform(size=(n, 1)))
    r[: n // 4] = 1.0
    return (r * z) @ np.linalg.inv(np.linalg.cholesky(pt))


@dataclass(frozen=True)
class SwitchPlan:
    """The switch from leg j to j+1: switching point s_sw [m], the input mode of each step
    before the entry step m into T ~ D (chosen by sampling; the certificates make the claim)."""

    j: int
    s_sw: float
    modes: tuple[str, ...]  # per step i < m: "+" / "-" (q = +-q_bar), "K" (law), "S" (clipped law)

    @property
    def m(self) -> int:
        return len(self.modes)

    def to_json(self) -> dict[str, Any]:
        return {"pair": [self.j, self.j + 1], "switch_point": self.s_sw, "modes": "".join(self.modes)}


def candidate(
    e: Any, psi: Any, gain: tuple[Any, Any], u_r: Any, q_bar: Any, dt: Any, modes: Any, clip: Any, sin: Any
) -> list[tuple[Any, Any]]:
    """xi'_0..xi'_len(modes) from xi'_0 = (e, psi) (numpy or sympy alike); the input at step i
    is +-q_bar, K xi'_i or clip(K xi'_i, q_bar) as modes[i] says."""
    ke, kp = gain
    out = [(e, psi)]
    for mode in modes:
        v = ke * e + kp * psi
        q = q_bar if mode == "+" else -q_bar if mode == "-" else v if mode == "K" else clip(v, q_bar)
        e, psi = e - dt * u_r * sin(psi), psi + dt * q
        out.append((e, psi))
    return out


def _window(design: Design) -> float:
    return (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt


#: the sampled room (1 - max over the samples of xi'^T P_T xi' at +-gamma) the plan's entry step
#: should leave: the first step with this much is taken, else the roomiest. Why: a thin entry makes
#: the interval certificate huge (the preset's lifted legs entered at step 3 with 0.014 of room:
#: 36 624 leaves; at step 4, 0.27).
ENTRY_ROOM = 0.2


def _sampled_plan(
    design: Design,
    ti: TerminalIngredients,
    j: int,
    e_bar: float,
    radii: tuple[float, ...],
    s: np.ndarray,
    xi: np.ndarray,
    gamma: float,
) -> tuple[str, ...] | None:
    """The saturated law's plan from every sample, as modes up to its entry step m into T ~ D
    (every sample passing every constraint on the way; m the first step with
    :data:`ENTRY_ROOM`, else the roomiest entry before a constraint fails), or None."""
    th = design.mission.reference_pitches()
    delta = th[j + 1] - th[j]
    dt, n = design.mpc.dt, design.mpc.horizon
    q_bar = design.limits.pitch_rate_max
    pt = np.array(ti.terminal_set)
    ke, kp = ti.gain
    e, p = xi[:, 0] * math.cos(delta) + s * math.sin(delta), xi[:, 1] - delta
    modes: list[str] = []
    best: tuple[float, int] | None = None  # (room, m)
    for k in range(1, n + 1):
        v = ke * e + kp * p
        modes.append(
            "+"
            if np.all(v >= q_bar)
            else "-"
            if np.all(v <= -q_bar)
            else "K"
            if np.all(np.abs(v) <= q_bar)
            else "S"
        )
        e, p = e - dt * ti.cruise_speed * np.sin(p), p + dt * np.clip(v, -q_bar, q_bar)
        if not np.all(np.abs(e) <= e_bar - radii[k]):
            break
        if k < n and not np.all(np.abs(th[j + 1] + p) <= design.limits.pitch_max):
            break
        room = 1.0 - max(
            float(np.max(np.einsum("ij,jk,ik->i", w, pt, w)))
            for w in (np.stack([e + sg * gamma, p], axis=1) for sg in (1, -1))
        )
        if room >= 0 and (best is None or room > best[0]):
            best = (room, k)
        if room >= ENTRY_ROOM:
            break
    return None if best is None else tuple(modes[: best[1]])


def plan_switch(
    design: Design, ti: TerminalIngredients, j: int, e_bar: float, radii: tuple[float, ...]
) -> SwitchPlan | None:
    """The plan for the switch from leg j to j+1: s_sw on a 5 m grid in [-300, 0], the centre of
    the longest stretch where the saturated law's plan passes from every sampled state of the
    window; None when none does."""
    xi = _sample_terminal(np.array(ti.terminal_set), 3000, seed=j)
    rng = np.random.default_rng(100 + j)
    frac = rng.uniform(size=len(xi))
    frac[:150], frac[150:300] = 0.0, 1.0
    s_of = lambda s0: s0 + frac * _window(design)  # noqa: E731
    grid = np.arange(-300.0, 0.0 + 1e-9, 5.0)
    gamma = vehicle_gamma(design)  # once: it is an exact derivation (sympy)
    ok = [_sampled_plan(design, ti, j, e_bar, radii, s_of(s0), xi, gamma) is not None for s0 in grid]
    best, run = (0, 0), (0, 0)
    for i, g in enumerate(ok):
        run = (run[0], i + 1) if g and run[1] == i else ((i, i + 1) if g else run)
        if g and run[1] - run[0] > best[1] - best[0]:
            best = run
    if best[1] == best[0]:
        return None
    s_sw = float(grid[(best[0] + best[1] - 1) // 2])
    modes = _sampled_plan(design, ti, j, e_bar, radii, s_of(s_sw), xi, gamma)
    return None if modes is None else SwitchPlan(j, s_sw, modes)


def switch_problems(
    design: Design,
    ti: TerminalIngredients,
    plan: SwitchPlan,
    e_bar: float,
    radii: tuple[float, ...],
    th_bar: sp.Expr,
    q_bar: sp.Expr,
) -> list[ForallProblem]:
    """The certified form of ``plan``: one problem per constraint of the candidate plan up to
    its entry step m, each "g/bound - 1 <= 0" (see the module table)."""
    j, m = plan.j, plan.m
    th = leg_pitches_exact(design)
    delta = th[j + 1] - th[j]
    cd, sd = (sp.radsimp(sp.expand_trig(f(delta))) for f in (sp.cos, sp.sin))
    dt = rational(design.mpc.dt)
    n = design.mpc.horizon
    gamma = gamma_exact(design)
    pt = sp.Matrix([[rational(v) for v in row] for row in ti.terminal_set])
    gain = (rational(ti.gain[0]), rational(ti.gain[1]))
    win = (rational(design.limits.surge_max) + rational(design.limits.heave_max)) * dt
    s = rational(plan.s_sw) + SIGMA * win
    traj = candidate(
        _E * cd + s * sd,
        _PSI - delta,
        gain,
        rational(ti.cruise_speed),
        q_bar,
        dt,
        plan.modes,
        # clip_b(v) = min(max(v, -b), b): v once (the Abs form repeats it twice per step); not
        # evaluated, since sympy's search for a dominated argument costs seconds per step and
        # finds none (v is not bounded by +-b for every (e, psi): the same terms either way)
        lambda v, b: sp.Min(sp.Max(v, -b, evaluate=False), b, evaluate=False),
        sp.sin,
    )
    parts = []
    for k in range(1, m + 1):
        e_prev, p_prev = traj[k - 1]
        if plan.modes[k - 1] == "K":
            parts.append((f"rate at step {k - 1}", (gain[0] * e_prev + gain[1] * p_prev) ** 2 / q_bar**2 - 1))
        e, p = traj[k]
        parts.append((f"corridor at step {k}", e**2 / rational(e_bar - radii[k]) ** 2 - 1))
        if k < n:
            parts.append((f"pitch at step {k}", (th[j + 1] + p) ** 2 / th_bar**2 - 1))
    e, p = traj[m]
    a, b, c = pt[0, 0], pt[0, 1], pt[1, 1]
    for sg in (1, -1):
        # v^T P_T v as a (v_1 + b/a v_2)^2 + (c - b^2/a) v_2^2 (exact; e once, psi twice)
        form = a * (e + sg * gamma + b / a * p) ** 2 + (c - b**2 / a) * p**2
        parts.append((f"xi_{m} {'+' if sg > 0 else '-'} (gamma, 0) in T", form - 1))
    xi = sp.Matrix([_E, _PSI])
    e_ext, p_ext = ti.extents
    be = sp.Rational(math.ceil(e_ext * 1.02 * 10**6) + 1, 10**6)
    bp = sp.Rational(math.ceil(p_ext * 1.02 * 10**6) + 1, 10**6)
    in_t = sp.expand((xi.T * pt * xi)[0] - 1)
    return [
        ForallProblem(
            name=f"pathfollow.leg_switch[{j}->{j + 1}]: {label}",
            variables=(_E, _PSI, SIGMA),
            box=((-be, be), (-bp, bp), (sp.Integer(0), sp.Integer(1))),
            objective=g,
            constraints=(in_t,),
            description=f"xi in T at s in [s_sw, s_sw + (u_bar + w_bar) dt), s_sw = {plan.s_sw}: the "
            f"plan (inputs {''.join(plan.modes)}: +-q_bar, law K, clipped law) meets {label} for leg {j + 1}",
        )
        for label, g in parts
    ]
