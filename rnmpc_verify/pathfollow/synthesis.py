"""Terminal ingredients of the path-following RNMPC, synthesized by SDP (cvxpy + Clarabel).

Error state xi = (e, psi), terminal law u = u_r, q = K xi, Euler map (:mod:`.dynamics`)
e+ = e - dt u_r sin psi + dt w cos psi, psi+ = psi + dt K xi. With sin psi = sigma psi and
sigma in [sigma_s, 1] on |psi| <= psi_s (sigma_s = sin(psi_s)/psi_s), the map is in the polytope
with vertices A(sigma) = [[1, -dt u_r sigma], [0, 1]] + B K, B = (0, dt), and the heave term
d in [-gamma, gamma] enters along E = (1, 0), gamma = w_bar dt + u_bar q_bar dt^2 / 2 the
vehicle's one-step error (the heave term dt w cos psi and the held-input flow's defect,
:func:`.dynamics.gamma`).

========================  =================================================  ==================
symbol                     meaning                                            code
========================  =================================================  ==================
T = {xi^T P_T xi <= 1}     terminal set (robustly invariant)                  ``terminal_set``
Q_T = P_T^-1, Y = K Q_T    the SDP's variables                                :func:`_invariance_sdp`
lambda, mu                 S-procedure multipliers: A^T P A - lambda P,        ``lam``, ``mu``
                           lambda + mu gamma^2 <= 1
|K xi| <= q_bar on T       [[q_bar^2, Y], [Y^T, Q_T]] >= 0                    :func:`_invariance_sdp`
|psi| <= psi_s on T        (Q_T)_22 <= psi_s^2 (also pitch: theta_l + psi)     :func:`_invariance_sdp`
V = xi^T P_V xi            terminal cost: V(xi+) - V(xi) + L <= 0 nominally    :func:`_decrease_sdp`
L                          q_e e^2 + q_psi psi^2 + r_q q^2 (weights of [mpc])  :func:`stage_weights`
========================  =================================================  ==================

The SDP works on the inclusion with a safety factor (heave inflated, q_bar and psi_s deflated by
``SYNTH_SLACK``) so that the certificates on the nonlinear map (:mod:`.certificates`) have room;
the floating-point result is a candidate only, never a claim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design import Design
from ..errors import SolverError
from .dynamics import gamma

__all__ = [
    "TerminalIngredients",
    "synthesize",
    "stage_weights",
    "leg_pitch_bound",
    "SYNTH_SLACK",
    "DEFAULT_SECTOR_DEG",
    "cross_track_cap",
    "partial_ingredients",
]

#: relative safety factor of the synthesis (heave x (1 + s), q_bar and psi bound x (1 - s)).
SYNTH_SLACK = 0.03
#: sector of the inclusion when the design gives none [deg].
DEFAULT_SECTOR_DEG = 10.0
_LAMBDAS = (0.5, 0.7, 0.8, 0.9, 0.95)


@dataclass(frozen=True)
class TerminalIngredients:
    """A candidate (u_r, K, P_T, P_V) with the SDP's multipliers; ``synthesized`` names what the
    SDP chose (the rest came from the design file)."""

    cruise_speed: float
    gain: tuple[float, float]
    terminal_set: tuple[tuple[float, float], tuple[float, float]]
    terminal_cost: tuple[tuple[float, float], tuple[float, float]]
    sector: float  # psi_s [rad]
    lam: float | None
    mu: float | None
    synthesized: tuple[str, ...]

    @property
    def extents(self) -> tuple[float, float]:
        """(max |e|, max |psi|) over the terminal set: sqrt of the diagonal of P_T^-1."""
        q = np.linalg.inv(np.array(self.terminal_set))
        return float(math.sqrt(q[0, 0])), float(math.sqrt(q[1, 1]))


def stage_weights(design: Design) -> tuple[float, float, float]:
    """(q_e, q_psi, r_q): the paper's z and theta weights and its pitch-rate weight carry over
    (the cross-track error is the depth error on a level leg)."""
    q, r, _ = design.mpc.weights()
    return float(q[1, 1]), float(q[2, 2]), float(r[1, 1])


def leg_pitch_bound(design: Design) -> float:
    """theta_bar - max_l |theta_l|: the |psi| that keeps |theta_l + psi| <= theta_bar on every leg."""
    return design.limits.pitch_max - max(abs(t) for t in design.mission.reference_pitches())


def _vertices(dt: float, u_r: float, sector: float) -> list[np.ndarray]:
    s_min = math.sin(sector) / sector
    return [np.array([[1.0, -dt * u_r * s], [0.0, 1.0]]) for s in (s_min, 1.0)]


def cross_track_cap(design: Design) -> float | None:
    """The largest |e| the terminal set may reach: the corridor less the structural tightening
    (N - 1) gamma of the last predicted state (None when the design sets no corridor)."""
    c = design.formulation.corridor
    return None if c is None else c - (design.mpc.horizon - 1) * gamma(design)


def _invariance_sdp(
    design: Design, u_r: float, sector: float, lam: float
) -> tuple[float, np.ndarray, np.ndarray, float] | None:
    import cvxpy as cp

    dt = design.mpc.dt
    d_bar = gamma(design) * (1 + SYNTH_SLACK)
    q_bar = design.limits.pitch_rate_max * (1 - SYNTH_SLACK)
    psi_max = min(sector, leg_pitch_bound(design)) * (1 - SYNTH_SLACK)
    qs = cp.Variable((2, 2), symmetric=True)
    y = cp.Variable((1, 2))
    mu = cp.Variable(nonneg=True)
    b = np.array([[0.0], [dt]])
    ev = np.array([[1.0], [0.0]])
    cons = []
    for a in _vertices(dt, u_r, sector):
        aq = a @ qs + b @ y
        m = cp.bmat(
            [
                [lam * qs, np.zeros((2, 1)), aq.T],
                [np.zeros((1, 2)), cp.reshape(mu, (1, 1), order="C"), ev.T],
                [aq, ev, qs],
            ]
        )
        cons.append((m + m.T) / 2 >> 0)
    cons += [
        lam + mu * d_bar**2 <= 1,
        cp.bmat([[np.array([[q_bar**2]]), y], [y.T, qs]]) >> 0,
        qs[1, 1] <= psi_max**2,
    ]
    cap = cross_track_cap(design)
    if cap is not None:
        if not (cap > 0):
            return None
        cons.append(qs[0, 0] <= (cap * (1 - SYNTH_SLACK)) ** 2)
    prob = cp.Problem(cp.Maximize(cp.log_det(qs)), cons)
    try:
        prob.solve(solver=cp.CLARABEL)
    except cp.SolverError:  # Clarabel gives up on some infeasible multipliers
        return None
    if prob.status != "optimal" or qs.value is None:
        return None
    mu_value = mu.value
    assert mu_value is not None  # set by the optimal solve
    return float(prob.value), np.array(qs.value), np.array(y.value), float(mu_value)


def _decrease_sdp(design: Design, u_r: float, gain: np.ndarray, sector: float) -> np.ndarray | None:
    """min trace P_V with V(A(sigma) xi) - V(xi) + L <= 0 written as an S-procedure in
    z = (e, psi, s), s = sin psi, with the sector fact (s - sigma_s psi)(psi - s) >= 0 on
    |psi| <= psi_s (the form the SOS engine re-certifies on the nonlinear map)."""
    import cvxpy as cp

    dt = design.mpc.dt
    q_e, q_p, r_q = stage_weights(design)
    s_min = math.sin(sector) / sector
    pv = cp.Variable((2, 2), symmetric=True)
    t1 = cp.Variable(nonneg=True)
    # xi+ = M z with z = (e, psi, s); xi = N z
    m = np.array([[1.0, 0.0, -dt * u_r], [dt * gain[0], 1.0 + dt * gain[1], 0.0]])
    n = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    k = np.array([[gain[0], gain[1], 0.0]])
    # the stage cost is inflated by SYNTH_SLACK: room for the decimal rounding of P_V and K
    lq = (1 + SYNTH_SLACK) * (np.diag([q_e, q_p, 0.0]) + r_q * k.T @ k)
    # (s - sigma_s psi)(psi - s) = -sigma_s psi^2 + (1 + sigma_s) psi s - s^2
    h = np.array([[0.0, 0, 0], [0, -s_min, (1 + s_min) / 2], [0, (1 + s_min) / 2, -1.0]])
    f = m.T @ pv @ m - n.T @ pv @ n + lq + t1 * h
    # room below 0 for the exact certificate (SOS rounding, interval faces); the tiny eta only
    # when no roomier cost exists
    for eta in (1e-2 * min(q_e, q_p), 1e-6 * max(q_e, q_p)):
        cons = [(f + f.T) / 2 << -eta * np.eye(3), pv >> 0]
        prob = cp.Problem(cp.Minimize(cp.trace(pv)), cons)
        try:
            prob.solve(solver=cp.CLARABEL)
        except cp.SolverError:
            continue
        if prob.status == "optimal" and pv.value is not None:
            return np.array(pv.value)
    return None


def _sym(m: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    s = (m + m.T) / 2
    return ((float(s[0, 0]), float(s[0, 1])), (float(s[1, 0]), float(s[1, 1])))


def partial_ingredients(design: Design) -> TerminalIngredients | None:
    """The file's own (u_r, K, P_T) when it gives them, with a placeholder cost (identity, not
    certified): lets the claims that need no terminal cost be decided when no cost exists."""
    fm = design.formulation
    if fm.gain is None or fm.terminal_set is None:
        return None
    u_r = fm.cruise_speed if fm.cruise_speed is not None else design.limits.surge_max
    sector = fm.sector if fm.sector is not None else math.radians(DEFAULT_SECTOR_DEG)
    return TerminalIngredients(
        float(u_r), fm.gain, fm.terminal_set, ((1.0, 0.0), (0.0, 1.0)), float(sector), None, None, ()
    )


def synthesize(design: Design) -> TerminalIngredients:
    """The terminal ingredients of a path-following design: those the file gives, the rest by SDP.

    Raises SolverError when no robustly invariant ellipsoid (or no terminal cost) exists for the
    inclusion at any of the multipliers tried: the caller reports that as the blocking condition.
    """
    fm = design.formulation
    u_r = fm.cruise_speed if fm.cruise_speed is not None else design.limits.surge_max
    sector = fm.sector if fm.sector is not None else math.radians(DEFAULT_SECTOR_DEG)
    chosen: list[str] = []
    lam = mu = None
    if fm.gain is not None and fm.terminal_set is not None:
        gain = np.array(fm.gain)
        pt = np.array(fm.terminal_set)
    else:
        best = None
        for lm in _LAMBDAS:
            res = _invariance_sdp(design, u_r, sector, lm)
            if res is not None and (best is None or res[0] > best[1][0]):
                best = (lm, res)
        if best is None:
            raise SolverError(
                f"no robustly invariant ellipsoid for |w| <= {design.limits.heave_max} with "
                f"|q| <= {math.degrees(design.limits.pitch_rate_max):.4g} deg/s at u_r = {u_r} "
                f"and dt = {design.mpc.dt} (inclusion sector {math.degrees(sector):.4g} deg, "
                f"cross-track cap {cross_track_cap(design)} m)"
            )
        lam, (_, qs, y, mu) = best[0], best[1]
        gain = (y @ np.linalg.inv(qs)).ravel()
        pt = np.linalg.inv(qs)
        chosen += ["gain", "terminal_set"]
    if fm.terminal_cost is not None:
        pv = np.array(fm.terminal_cost)
    else:
        got = _decrease_sdp(design, u_r, gain, sector)
        if got is None:
            raise SolverError(f"no terminal cost with V(xi+) - V(xi) + L <= 0 for K = {list(gain)}")
        pv = got
        chosen.append("terminal_cost")
    return TerminalIngredients(
        float(u_r),
        (float(gain[0]), float(gain[1])),
        _sym(pt),
        _sym(pv),
        float(sector),
        lam,
        mu,
        tuple(chosen),
    )
