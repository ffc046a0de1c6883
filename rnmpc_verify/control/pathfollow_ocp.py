"""The OCP of the path-following RNMPC on the shared multiple-shooting skeleton.

The followed leg ends at waypoint p_l = (x_l, z_l) with pitch theta_l (Eq. 1); its tangent and
normal are those of :func:`rnmpc_verify.pathfollow.dynamics.frame`, t = (cos theta_l, -sin
theta_l), n = (sin theta_l, cos theta_l). The decision vector, the gaps of the Euler model (9c)
and the obstacle rows (31) are :class:`.transcription.Shooting`'s, written once for both
formulations; the state stays inertial, and e, psi are functions of it:

=========================================  ===============================================  ==============
symbol                                      meaning                                          code
=========================================  ===============================================  ==============
p = (x_l, z_l, theta_l, slots)              the leg's end and pitch, then the obstacle slots  ``p``
e_i = n . (p_i - p_l), psi_i = theta_i      cross-track and pitch error of x_i; the           ``_errors``
- theta_l                                   along-track s is free (no cost, no row)
L = q_e e^2 + q_psi psi^2 + r_u (u - u_r)^2  stage cost: q_e, q_psi, r_q of                    ``cost``
+ r_q q^2                                   ``pathfollow.synthesis.stage_weights``, r_u = R_11
V = xi_N^T P_V xi_N                         terminal cost (``[formulation].terminal_cost``)   ``cost``
|e_i| <= e_bar - r_i, i = 1..N-1            the tightened corridor X_i                        ``ig_corr``
(xi_N +- (gamma, 0))^T P_T (...) <= 1       xi_N in T ~ D, gamma = pathfollow.dynamics.gamma``ig_term``
dist(x_i, slot m) >= rr_m + r_i, i = 1..N   obstacle rows (31), tightened by the same r_i     ``ig_obs``
|theta_i| <= theta_bar                      pitch (13): psi is exact under heave, no          ``lbx``/``ubx``
                                            tightening
=========================================  ===============================================  ==============

Why these rows: they are the hypotheses of ``pathfollow.conditions.recursive_feasibility`` (the
shifted plan meets X_i when the old one met X_{i+1}; its last state lies in T, where the
terminal law is admissible and maps it into T ~ D) with r_i of ``conditions.tightening``; the
surge term vanishes on the terminal law (u = u_r), so the certified decrease is unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import Design
from .codegen import BufferedFunction
from .transcription import PlanLayout, Shooting

__all__ = ["PathPlanCheck", "PathTranscription", "TERMINAL_ROWS_PF"]

#: terminal rows: xi_N + (gamma, 0) and xi_N - (gamma, 0) in T
TERMINAL_ROWS_PF = 2
_INF = math.inf


@dataclass(frozen=True)
class PathPlanCheck:
    """Worst violation of each row of the path-following OCP by a plan (0 when satisfied)."""

    initial: float  # |x_hat(k|k) - x_k|
    dynamics: float  # max gap (9c)
    surge: float  # [m/s]
    pitch_rate: float  # [rad/s]
    pitch: float  # |theta_i| <= theta_bar [rad]
    obstacle: float  # tightened (31) [m]
    corridor: float  # |e_i| <= e_bar - r_i [m]
    terminal: float  # xi_N in T ~ D (in units of the ellipsoid's level)
    finite: bool
    tol: float

    _NAMES = ("initial", "dynamics", "surge", "pitch_rate", "pitch", "obstacle", "corridor", "terminal")

    @property
    def ok(self) -> bool:
        return bool(self.finite and max(getattr(self, n) for n in self._NAMES) <= self.tol)

    def worst(self) -> tuple[str, float]:
        """The most violated row and by how much."""
        vals = [getattr(self, n) for n in self._NAMES]
        i = int(np.argmax(vals))
        return self._NAMES[i], float(vals[i])


class PathTranscription(PlanLayout):
    """The NLP of the module table as CasADi expressions, with index maps (built once per
    configuration). Row order per stage: the gap, then the stage's corridor and obstacle rows."""

    def __init__(
        self,
        design: Design,
        radii: Sequence[float],
        corridor: float,
        cruise_speed: float,
        terminal_set: np.ndarray,
        terminal_cost: np.ndarray,
        max_circles: int,
        objective_scale: float,
    ) -> None:
        import casadi as ca

        from ..pathfollow.dynamics import gamma as vehicle_gamma
        from ..pathfollow.synthesis import stage_weights

        sh = Shooting(design, max_circles)
        N, M, X, U, p = sh.N, sh.M, sh.X, sh.U, sh.p
        self.N, self.M = N, M
        q_e, q_p, r_q = stage_weights(design)
        r_u = float(design.mpc.weights()[1][0, 0])
        pt, pv = ca.DM(np.asarray(terminal_set)), ca.DM(np.asarray(terminal_cost))
        errs = [_errors(X[i], p) for i in range(N + 1)]
        cost: Any = 0
        for i in range(N):
            e, psi = errs[i]
            cost += q_e * e**2 + q_p * psi**2 + r_u * (U[i][0] - cruise_speed) ** 2 + r_q * U[i][1] ** 2
        xi_n = ca.vertcat(*errs[N])
        cost += ca.bilin(pv, xi_n, xi_n)
        gaps = sh.dynamics_gaps()
        clear = sh.clearance_rows(radii)
        # the vehicle's one-step error (heave and the held-input flow), as the claims use it
        gamma = vehicle_gamma(design)
        g: list[Any] = []
        obs_rows: list[list[int]] = []
        corr_rows: list[int] = []
        dyn_rows: list[int] = []
        n_rows = 0
        for i in range(N):
            g.append(gaps[i])
            dyn_rows += [n_rows, n_rows + 1, n_rows + 2]
            n_rows += 3
            if i >= 1:
                g.append(errs[i][0])
                corr_rows.append(n_rows)
                n_rows += 1
                g.extend(clear[i - 1])
                obs_rows.append(list(range(n_rows, n_rows + M)))
                n_rows += M
        g.extend(clear[N - 1])
        obs_rows.append(list(range(n_rows, n_rows + M)))
        n_rows += M
        for sg in (1.0, -1.0):
            v = xi_n + ca.DM([sg * gamma, 0.0])
            g.append(ca.bilin(pt, v, v))
        self.ig_term = np.arange(n_rows, n_rows + TERMINAL_ROWS_PF)
        n_rows += TERMINAL_ROWS_PF
        w = ca.vertcat(*sh.core)
        self.nlp = {"x": w, "p": p, "f": objective_scale * cost, "g": ca.vertcat(*g)}
        self.nx = int(w.shape[0])
        self.ng = n_rows
        self.ix, self.iu = sh.ix, sh.iu
        self.ig_obs = np.array(obs_rows, dtype=int).reshape(N, M)
        self.ig_corr = np.array(corr_rows, dtype=int)
        self.ig_dyn = np.array(dyn_rows, dtype=int)
        self.gfun = ca.Function("rnmpc_pf_g", [w, p], [self.nlp["g"]])
        self.lbx, self.ubx = sh.box(self.nx, np.full(N, design.limits.pitch_max))
        self.lbg = np.zeros(self.ng)
        self.ubg = np.zeros(self.ng)
        self.lbg[self.ig_obs] = -_INF  # used slots are set to 0 per call
        self.ubg[self.ig_obs] = _INF
        room = corridor - np.asarray(radii, dtype=float)[1:N]
        self.lbg[self.ig_corr], self.ubg[self.ig_corr] = -room, room
        self.lbg[self.ig_term], self.ubg[self.ig_term] = -_INF, 1.0

    def check(
        self,
        gfun: BufferedFunction,
        w: np.ndarray,
        p: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        ubg: np.ndarray,
        x0: np.ndarray,
        terminal_on: bool,
        tol: float,
    ) -> PathPlanCheck:
        """:class:`PathPlanCheck` of an answer: g re-evaluated at ``w``; the terminal rows are always
        checked (this formulation always imposes them; ``terminal_on`` is the chain's argument)."""
        del terminal_on
        if not np.all(np.isfinite(w)):
            return PathPlanCheck(_INF, _INF, _INF, _INF, _INF, _INF, _INF, _INF, False, tol)
        (g,), _ = gfun(w, p)
        out = np.maximum(lbx - w, w - ubx)
        viol = np.maximum(lbg - g, g - ubg)

        def worst(idx: np.ndarray) -> float:
            return float(max(0.0, np.max(viol[idx]))) if idx.size else 0.0

        return PathPlanCheck(
            initial=float(np.max(np.abs(w[self.ix[0]] - x0))),
            dynamics=float(np.max(np.abs(g[self.ig_dyn]))),
            surge=float(max(0.0, np.max(out[self.iu[:, 0]]))),
            pitch_rate=float(max(0.0, np.max(out[self.iu[:, 1]]))),
            pitch=float(max(0.0, np.max(out[self.ix[1:, 2]]))),
            obstacle=worst(self.ig_obs.ravel()),
            corridor=worst(self.ig_corr),
            terminal=worst(self.ig_term),
            finite=bool(np.all(np.isfinite(g))),
            tol=tol,
        )


def _errors(x: Any, p: Any) -> tuple[Any, Any]:
    """(e, psi) of an inertial state x for the leg in p = (x_l, z_l, theta_l, ...)."""
    import casadi as ca

    th = p[2]
    return ca.sin(th) * (x[0] - p[0]) + ca.cos(th) * (x[1] - p[1]), x[2] - th
