"""The leg switch: the terminal set of leg l, met at the switching point, lies in the feasible
region of leg l+1 (the OCP of leg l+1 has a feasible plan from every such state).

Let Delta = theta_{l+1} - theta_l, T_l the terminal set in leg l's frame, s_sw < 0 the switching
point (along-track, before waypoint l), and the switching rule: switch at the first sample with
s >= s_sw. The RNMPC of leg l may use any surge up to u_bar, so s advances by at most
(u_bar + w_bar) dt per step: s in [s_sw, s_sw + (u_bar + w_bar) dt) and, in leg l+1's frame
(:func:`.dynamics.switch_map`), e' = e cos Delta + s sin Delta, psi' = psi - Delta.

=================================  ===============================================  ===========
symbol                              meaning                                          code
=================================  ===============================================  ===========
sigma in [0, 1]                     where in the window: s = s_sw + sigma (u_bar + w_bar) dt
candidate                           q_k = sat_{q_bar}(K xi'_k), u = u_r, N steps (nominal)  :func:`candidate`
corridor                            |e'_k| <= e_bar - r_k, k = 1..N                   in ``objective``
pitch                               |theta_{l+1} + psi'_k| <= theta_bar, k = 1..N-1    in ``objective``
terminal                            xi'_m + (+-gamma, 0) in T (xi'_m in T ~ D), m <= N  in ``objective``
=================================  ===============================================  ===========

One ForallProblem per constraint of the plan and consecutive pair, each normalised
(g / bound - 1), over (e, psi, sigma) with xi in T_l: all certified means the candidate plan is
feasible for every state the switch can meet, so leg l+1's RNMPC starts feasible and recursive
feasibility (:func:`.conditions.recursive_feasibility`) carries on. s_sw is chosen by sampling
(the centre of the sampled feasible stretch); only the certificate makes the claim.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import sympy as sp

from ..certify.problem import ForallProblem
from ..design import Design
from .certificates import rational
from .synthesis import TerminalIngredients

__all__ = ["leg_pitches_exact", "switch_point", "switch_problems", "candidate", "entry_step", "SIGMA"]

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


def candidate(
    e: Any, psi: Any, ti: TerminalIngredients, q_bar: Any, dt: Any, steps: int, sin: Any, clip: Any
) -> list[tuple[Any, Any]]:
    """The candidate plan's nominal states xi'_1..xi'_N from xi'_0 (numpy or sympy alike)."""
    ke, kp = ti.gain
    out = []
    for _ in range(steps):
        q = clip(ke * e + kp * psi, q_bar)
        e, psi = e - dt * ti.cruise_speed * sin(psi), psi + dt * q
        out.append((e, psi))
    return out


def _feasible(
    design: Design,
    ti: TerminalIngredients,
    delta: float,
    theta_next: float,
    e_bar: float,
    radii: tuple[float, ...],
    s: np.ndarray,
    xi: np.ndarray,
) -> np.ndarray:
    dt, n = design.mpc.dt, design.mpc.horizon
    gamma = design.limits.heave_max * dt
    pt = np.array(ti.terminal_set)
    e0 = xi[:, 0] * math.cos(delta) + s * math.sin(delta)
    p0 = xi[:, 1] - delta
    traj = candidate(e0, p0, ti, design.limits.pitch_rate_max, dt, n, np.sin, lambda v, b: np.clip(v, -b, b))
    ok = np.ones(len(s), bool)
    for k, (e, p) in enumerate(traj, start=1):
        ok &= np.abs(e) <= e_bar - radii[k]
        if k < n:
            ok &= np.abs(theta_next + p) <= design.limits.pitch_max
    e, p = traj[-1]
    for sg in (1, -1):
        v = np.stack([e + sg * gamma, p], axis=1)
        ok &= np.einsum("ij,jk,ik->i", v, pt, v) <= 1
    return ok


def switch_point(
    design: Design, ti: TerminalIngredients, j: int, e_bar: float, radii: tuple[float, ...]
) -> float | None:
    """s_sw for the switch from leg j to j+1: the centre of the longest stretch of candidate
    points where every sampled state of the window passes (None when none does)."""
    th = design.mission.reference_pitches()
    delta = th[j + 1] - th[j]
    xi = _sample_terminal(np.array(ti.terminal_set), 4000, seed=j)
    win = (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt
    rng = np.random.default_rng(100 + j)
    frac = rng.uniform(size=len(xi))
    frac[:200], frac[200:400] = 0.0, 1.0
    grid = np.arange(-300.0, 0.0 + 1e-9, 5.0)
    good = [
        bool(np.all(_feasible(design, ti, delta, th[j + 1], e_bar, radii, s0 + frac * win, xi)))
        for s0 in grid
    ]
    best, run = (0, 0), (0, 0)
    for i, g in enumerate(good):
        run = (run[0], i + 1) if g and run[1] == i else ((i, i + 1) if g else run)
        if g and run[1] - run[0] > best[1] - best[0]:
            best = run
    if best[1] == best[0]:
        return None
    return float(grid[(best[0] + best[1] - 1) // 2])


def switch_problems(
    design: Design,
    ti: TerminalIngredients,
    j: int,
    s_sw: float,
    e_bar: float,
    radii: tuple[float, ...],
    th_bar: sp.Expr,
    q_bar: sp.Expr,
    steps: int,
) -> list[ForallProblem]:
    """The certified form of the switch from leg j to j+1: one problem per constraint of the
    candidate plan up to ``steps`` (its entry into T ~ D, see :func:`entry_step`), each
    "g/bound - 1 <= 0"."""
    th = leg_pitches_exact(design)
    delta = th[j + 1] - th[j]
    dt = rational(design.mpc.dt)
    n = design.mpc.horizon
    gamma = rational(design.limits.heave_max) * dt
    pt = sp.Matrix([[rational(v) for v in row] for row in ti.terminal_set])
    exact = TerminalIngredients(
        rational(ti.cruise_speed),
        tuple(rational(g) for g in ti.gain),
        ti.terminal_set,
        ti.terminal_cost,
        ti.sector,
        None,
        None,
        (),
    )
    win = (rational(design.limits.surge_max) + rational(design.limits.heave_max)) * dt
    s = rational(s_sw) + SIGMA * win
    e0 = _E * sp.cos(delta) + s * sp.sin(delta)
    traj = candidate(
        e0,
        _PSI - delta,
        exact,
        q_bar,
        dt,
        steps,
        sp.sin,
        # sat_b(v) = (|v + b| - |v - b|)/2: Abs has an interval extension, and no
        # symbolic Max/Min (whose sympy derivatives do not finish) enters the problem
        lambda v, b: (sp.Abs(v + b) - sp.Abs(v - b)) / 2,
    )
    parts = []
    for k, (e, p) in enumerate(traj, start=1):
        parts.append((f"corridor at step {k}", e**2 / rational(e_bar - radii[k]) ** 2 - 1))
        if k < min(n, steps + 1):
            parts.append((f"pitch at step {k}", (th[j + 1] + p) ** 2 / th_bar**2 - 1))
    e, p = traj[-1]
    for sg in (1, -1):
        v = sp.Matrix([e + sg * gamma, p])
        parts.append((f"xi_N {'+' if sg > 0 else '-'} (gamma, 0) in T", (v.T * pt * v)[0] - 1))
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
            description=f"xi in T at s in [s_sw, s_sw + (u_bar + w_bar) dt), s_sw = {s_sw}: the "
            f"saturated terminal law's plan meets {label} for leg {j + 1}",
        )
        for label, g in parts
    ]


def entry_step(design: Design, ti: TerminalIngredients, j: int, s_sw: float) -> int | None:
    """The first step m <= N at which every sampled state of the window has the candidate's xi'_m
    in T ~ D (after it the terminal law keeps the plan in T ~ D, inside X_{N-1}); None if none."""
    th = design.mission.reference_pitches()
    delta = th[j + 1] - th[j]
    pt = np.array(ti.terminal_set)
    xi = _sample_terminal(pt, 4000, seed=j)
    win = (design.limits.surge_max + design.limits.heave_max) * design.mpc.dt
    s = s_sw + np.random.default_rng(200 + j).uniform(size=len(xi)) * win
    gamma = design.limits.heave_max * design.mpc.dt
    traj = candidate(
        xi[:, 0] * math.cos(delta) + s * math.sin(delta),
        xi[:, 1] - delta,
        ti,
        design.limits.pitch_rate_max,
        design.mpc.dt,
        design.mpc.horizon,
        np.sin,
        lambda v, b: np.clip(v, -b, b),
    )
    for k, (e, p) in enumerate(traj, start=1):
        ok = np.ones(len(s), bool)
        for sg in (1, -1):
            v = np.stack([e + sg * gamma, p], axis=1)
            ok &= np.einsum("ij,jk,ik->i", v, pt, v) <= 1
        if ok.all():
            return k
    return None
