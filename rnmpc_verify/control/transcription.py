"""The transcription of Eq. (9): shared symbols, the hard and the soft NLP, and the plan check.

Symbols: ``x{i}`` (3) and ``u{i}`` (2) are x_hat(k+i|k), u(k+i|k) of (6), (9); ``p`` holds the
target x_l (10a) and per obstacle slot m the centre p_o and r_o + R + d_min (31); the decision
vector is ``[x_0, u_0, x_1, u_1, ..., x_N]`` (multiple shooting), x_0 fixed by its bounds, gaps
x_{i+1} - f(x_i, u_i) = 0 (9c), the objective (10) scaled by 1/(lambda_max (N u_bar dt)^2).

The terminal rows of (22)-(23) are written once (:func:`terminal_rows`) and evaluated by both
CasADi (the NLP's rows) and numpy (:func:`check_plan`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import Design
from ..model import nominal_casadi, nominal_numpy
from ..settings import RNMPC_FEASIBILITY_TOL
from .base import Circle
from .codegen import BufferedFunction

__all__ = [
    "PlanLayout",
    "PlanCheck",
    "check_plan",
    "terminal_rows",
    "terminal_bounds",
    "TERMINAL_ROWS",
    "Shooting",
    "Ocp",
    "Transcription",
    "SoftTranscription",
]

#: terminal rows: V, two cone rows, -theta (z - z_l), x - x_l, theta
TERMINAL_ROWS = 6
_NT = TERMINAL_ROWS
_INF = math.inf


def terminal_rows(xn: Any, e: Any, quad: Callable[[Any], Any]) -> list[Any]:
    """The rows of the terminal set (22)-(23) at x_N with e = x_N - x_l, for numpy or CasADi.

    ``quad(e)`` is ||e||_P^2 in the caller's library. Rows: V = ||e||_P^2 <= epsilon_f (23);
    the cone 2|z - z_l| <= |x - x_l| with x - x_l <= 0 as ``e_x + 2 e_z <= 0`` and
    ``e_x - 2 e_z <= 0``; ``-theta e_z <= 0``; ``e_x <= 0``; |theta| <= theta_bar_f (22).
    Bounds: :func:`terminal_bounds`.
    """
    return [quad(e), e[0] + 2 * e[1], e[0] - 2 * e[1], -xn[2] * e[1], e[0], xn[2]]


def terminal_bounds(design: Design, eps_f: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds (lo, hi) of :func:`terminal_rows`."""
    tp = design.terminal.pitch_max
    lo = np.array([-_INF] * 5 + [-tp])
    hi = np.array([eps_f, 0.0, 0.0, 0.0, 0.0, tp])
    return lo, hi


# --------------------------------------------------------------------------- the plan check


@dataclass(frozen=True)
class PlanCheck:
    """Worst violation of each constraint of Eq. (9) by a plan (0 when satisfied; units as the constraint)."""

    initial: float  # |x_hat(k|k) - x_k| (9b)
    dynamics: float  # max |x_hat(i+1) - f(x_hat(i), u(i))| (9c)
    surge: float  # max violation of surge_min <= u <= surge_max (14) [m/s]
    pitch_rate: float  # max violation of |q| <= q_bar (14) [rad/s]
    pitch: float  # max violation of the tightened |theta_i| <= theta_bar - pitch[i] (9d) [rad]
    obstacle: float  # max violation of the tightened (31) over all circles and steps [m]
    terminal: float  # max violation of (22)-(23) when enforced, else 0
    finite: bool  # every number of the plan is finite
    tol: float

    @property
    def ok(self) -> bool:
        worst = max(
            self.initial, self.dynamics, self.surge, self.pitch_rate, self.pitch, self.obstacle, self.terminal
        )
        return bool(self.finite and worst <= self.tol)

    def worst(self) -> tuple[str, float]:
        """The most violated constraint and by how much."""
        names = ("initial", "dynamics", "surge", "pitch_rate", "pitch", "obstacle", "terminal")
        vals = [getattr(self, n) for n in names]
        i = int(np.argmax(vals))
        return names[i], float(vals[i])


def check_plan(
    design: Design,
    plan: np.ndarray,
    inputs: np.ndarray,
    state: np.ndarray,
    circles: Sequence[Circle],
    position_radii: Sequence[float] | np.ndarray,
    pitch_radii: Sequence[float] | np.ndarray,
    target: Sequence[float] | np.ndarray | None = None,
    epsilon_f: float | None = None,
    tol: float = RNMPC_FEASIBILITY_TOL,
) -> PlanCheck:
    """Check a plan against every constraint of Eq. (9), all ``circles`` (not only the solver's slots).

    ``position_radii``/``pitch_radii`` are the tightening radii for i = 0..N (zeros: untightened).
    The terminal set is checked when ``epsilon_f`` is given (then ``target`` is needed).
    """
    lim, veh, mpc = design.limits, design.vehicle, design.mpc
    plan = np.asarray(plan, dtype=float)
    inputs = np.asarray(inputs, dtype=float)
    n = inputs.shape[0]
    finite = bool(np.all(np.isfinite(plan)) and np.all(np.isfinite(inputs)))
    if not finite:
        return PlanCheck(_INF, _INF, _INF, _INF, _INF, _INF, _INF, False, tol)
    initial = float(np.max(np.abs(plan[0] - np.asarray(state, dtype=float))))
    pred = nominal_numpy(plan[:-1], inputs, mpc.dt)
    dynamics = float(np.max(np.abs(plan[1:] - pred)))
    u, q = inputs[:, 0], inputs[:, 1]
    surge = float(max(0.0, np.max(lim.surge_min - u), np.max(u - lim.surge_max)))
    rate = float(max(0.0, np.max(np.abs(q) - lim.pitch_rate_max)))
    th_bound = lim.pitch_max - np.asarray(pitch_radii, dtype=float)[1 : n + 1]
    pitch = float(max(0.0, np.max(np.abs(plan[1:, 2]) - th_bound)))
    obstacle = 0.0
    if circles:
        c = np.array([[ci.x, ci.z, ci.radius] for ci in circles], dtype=float)
        d = np.hypot(plan[1:, None, 0] - c[None, :, 0], plan[1:, None, 1] - c[None, :, 1])
        need = (
            c[None, :, 2]
            + veh.collision_radius
            + mpc.safe_distance
            + np.asarray(position_radii, dtype=float)[1 : n + 1, None]
        )
        obstacle = float(max(0.0, np.max(need - d)))
    terminal = 0.0
    if epsilon_f is not None:
        if target is None:
            raise ValueError("check_plan: the terminal check needs the target x_l")
        P = np.array(design.mpc.P)
        xn = plan[-1]
        e = xn - np.asarray(target, float)
        rows = np.array(terminal_rows(xn, e, lambda v: v @ P @ v))
        lo, hi = terminal_bounds(design, epsilon_f)
        terminal = float(max(0.0, np.max(lo - rows), np.max(rows - hi)))
    return PlanCheck(initial, dynamics, surge, rate, pitch, obstacle, terminal, True, tol)


# --------------------------------------------------------------------------- the transcription


class Shooting:
    """The multiple-shooting skeleton both formulations share (paper form, path following).

    Symbols ``x{i}`` (3), ``u{i}`` (2), i = 0..N, and the parameter ``p`` = [3 target values, then
    per obstacle slot m the centre and r_o + R + d_min]; the core layout ``[x_0, u_0, ..., x_N]``
    with its index maps; the gaps x_{i+1} - f(x_i, u_i) (9c) of the nominal Euler model (5); the
    obstacle clearances dist(x_i, slot m) - rr_m - position[i] (31) for i = 1..N; the box of U (14)
    and of the pitch. What the target means and the cost are the formulation's.
    """

    def __init__(self, design: Design, max_circles: int) -> None:
        import casadi as ca

        mpc, lim = design.mpc, design.limits
        N, M = mpc.horizon, max_circles
        self.N, self.M, self.limits = N, M, lim
        self.f = nominal_casadi(mpc.dt)
        X = [ca.SX.sym(f"x{i}", 3) for i in range(N + 1)]
        U = [ca.SX.sym(f"u{i}", 2) for i in range(N)]
        p = ca.SX.sym("p", 3 + 3 * M)
        self.X, self.U, self.p = X, U, p
        self.core: list[Any] = []
        for i in range(N):
            self.core += [X[i], U[i]]
        self.core.append(X[N])
        self.n_core = 5 * N + 3
        self.ix = np.array([[5 * i + j for j in range(3)] for i in range(N + 1)])
        self.iu = np.array([[5 * i + 3 + j for j in range(2)] for i in range(N)])

    def dynamics_gaps(self) -> list[Any]:
        """x_{i+1} - f(x_i, u_i), i = 0..N-1 (9c)."""
        return [self.X[i + 1] - self.f(self.X[i], self.U[i]) for i in range(self.N)]

    def clearance_rows(self, position: Sequence[float] | np.ndarray) -> list[list[Any]]:
        """[i - 1][m]: dist(x_i, slot m) - rr_m - position[i] (31), step i = 1..N, slot m."""
        import casadi as ca

        p, out = self.p, []
        for i in range(1, self.N + 1):
            rows = []
            for m in range(self.M):
                c = p[3 + 3 * m : 6 + 3 * m]
                # distance form (metres) scales better than the squared form; 1e-9 keeps sqrt smooth
                dist = ca.sqrt((self.X[i][0] - c[0]) ** 2 + (self.X[i][1] - c[1]) ** 2 + 1e-9)
                rows.append(dist - c[2] - float(position[i]))
            out.append(rows)
        return out

    def box(self, nx: int, pitch_bound: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of a decision vector of length ``nx``: the input set U (14) on every u_i and
        |theta_i| <= ``pitch_bound[i - 1]`` for i = 1..N; everything else free."""
        lim = self.limits
        lbx = np.full(nx, -_INF)
        ubx = np.full(nx, _INF)
        for i in range(self.N):
            lbx[self.iu[i]] = (lim.surge_min, -lim.pitch_rate_max)
            ubx[self.iu[i]] = (lim.surge_max, lim.pitch_rate_max)
        for i in range(1, self.N + 1):
            b = float(pitch_bound[i - 1])
            lbx[self.ix[i, 2]] = -b
            ubx[self.ix[i, 2]] = b
        return lbx, ubx


class Ocp(Shooting):
    """The parts of Eq. (9) that both paper-form transcriptions share, each formula written once.

    On :class:`Shooting` (target p[0:3] = x_l (10a)): the scaled cost (10); the gaps (9c); the
    obstacle clearances (31); the ``_NT`` terminal rows (22)-(23) at x_N. The transcriptions
    order these rows and add their own.
    """

    def __init__(
        self,
        design: Design,
        position: Sequence[float] | np.ndarray,
        pitch: Sequence[float] | np.ndarray,
        max_circles: int,
        objective_scale: float,
    ) -> None:
        import casadi as ca

        super().__init__(design, max_circles)
        N, lim, X, U = self.N, self.limits, self.X, self.U
        Q, R, P = design.mpc.weights()
        tgt = self.p[0:3]
        cost: Any = 0  # becomes a casadi SX
        for i in range(N):
            e = X[i] - tgt
            cost += ca.bilin(ca.DM(Q), e, e) + ca.bilin(ca.DM(R), U[i], U[i])
        e = X[N] - tgt
        cost += ca.bilin(ca.DM(P), e, e)
        self.cost = objective_scale * cost
        self.gaps = self.dynamics_gaps()
        self.clearance = self.clearance_rows(position)
        self.terminal = ca.vertcat(*terminal_rows(X[N], e, lambda v: ca.bilin(ca.DM(P), v, v)))
        #: theta_bar - pitch[i], i = 1..N: the tightened pitch bound (9d)
        self.tightened_pitch = lim.pitch_max - np.asarray(pitch, dtype=float)[1 : N + 1]


class PlanLayout:
    """Where the plan's states and inputs sit in a decision vector (``nx``, ``ix``, ``iu``)."""

    nx: int
    ix: np.ndarray
    iu: np.ndarray

    def pack(self, plan: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        w = np.empty(self.nx)
        # flat index maps made once per layout (ravel of a fancy index copies on every call)
        flat = self.__dict__.get("_flat")
        if flat is None:
            flat = self.__dict__["_flat"] = (self.ix.ravel(), self.iu.ravel())
        w[flat[0]] = plan.ravel()
        w[flat[1]] = inputs.ravel()
        return w

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return w[self.ix], w[self.iu]


class Transcription(PlanLayout):
    """The NLP of Eq. (9) as CasADi expressions, with index maps (built once per configuration)."""

    def __init__(
        self,
        design: Design,
        position: Sequence[float] | np.ndarray,
        pitch: Sequence[float] | np.ndarray,
        max_circles: int,
        objective_scale: float,
    ) -> None:
        import casadi as ca

        ocp = Ocp(design, position, pitch, max_circles, objective_scale)
        N, M = ocp.N, ocp.M
        self.N, self.M = N, M
        w = ca.vertcat(*ocp.core)
        g: list[Any] = []
        eq: list[bool] = []
        obs_rows: list[list[int]] = []

        def obstacles(i: int) -> None:
            obs_rows.append(list(range(len(eq), len(eq) + M)))
            g.extend(ocp.clearance[i - 1])
            eq.extend([False] * M)

        # row order per stage: the gap x_{i+1} - f(x_i, u_i), then the constraints on x_i
        # (the stage-wise layout fatrop's manual structure expects; the others do not care)
        for i in range(N):
            g.append(ocp.gaps[i])
            eq += [True] * 3
            if i >= 1:
                obstacles(i)
        obstacles(N)
        term_rows = list(range(len(eq), len(eq) + _NT))
        g.append(ocp.terminal)
        eq += [False] * _NT
        dyn_rows = [r for r in range(len(eq)) if eq[r]]
        self.nlp = {"x": w, "p": ocp.p, "f": ocp.cost, "g": ca.vertcat(*g)}
        self.equality = eq
        self.nx = int(w.shape[0])
        self.ng = int(self.nlp["g"].shape[0])
        self.ix, self.iu = ocp.ix, ocp.iu
        self.ig_obs = np.array(obs_rows, dtype=int).reshape(N, M)  # row of (step i+1, slot m)
        self.ig_term = np.array(term_rows)
        self.ig_dyn = np.array(dyn_rows)
        self.gfun = ca.Function("rnmpc_g", [w, ocp.p], [self.nlp["g"]])
        # constant bounds; x_0 and the slot/terminal rows are filled per call
        self.lbx, self.ubx = ocp.box(self.nx, ocp.tightened_pitch)
        self.lbg = np.zeros(self.ng)
        self.ubg = np.zeros(self.ng)
        self.lbg[self.ig_obs] = -_INF
        self.ubg[self.ig_obs] = _INF
        self.lbg[self.ig_term] = -_INF
        self.ubg[self.ig_term] = _INF
        self._check_maps()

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
    ) -> PlanCheck:
        """:class:`PlanCheck` of a solver's answer: g re-evaluated at ``w``, rows grouped by constraint."""
        if not np.isfinite(w).all():
            return PlanCheck(_INF, _INF, _INF, _INF, _INF, _INF, _INF, False, tol)
        (g,), _ = gfun(w, p)
        lo = np.maximum(lbx - w, w - ubx)  # > 0 where a bound is violated
        # one reduction over the concatenated groups (each np.max on a handful of entries costs
        # more than the arithmetic); the maxima are exact, so the values are those of a max per group
        seg = np.concatenate(
            (
                np.abs(w[self._ix0] - x0),
                np.abs(g[self.ig_dyn]),
                lo[self._iu_surge],
                lo[self._iu_rate],
                lo[self._ix_pitch],
                lbg[self._ig_obs_flat] - g[self._ig_obs_flat],
            )
        )
        initial, dyn, surge, rate, pitch, obs = np.maximum.reduceat(seg, self._check_offsets).tolist()
        term = 0.0
        if terminal_on:
            t = self.ig_term
            term = float(max(0.0, np.max(lbg[t] - g[t]), np.max(g[t] - ubg[t])))
        return PlanCheck(
            initial=initial,
            dynamics=dyn,
            surge=max(0.0, surge),
            pitch_rate=max(0.0, rate),
            pitch=max(0.0, pitch),
            obstacle=max(0.0, obs),
            terminal=term,
            finite=bool(np.isfinite(g).all()),
            tol=tol,
        )

    def _check_maps(self) -> None:
        """Flat index maps of :meth:`check`'s groups and where each group starts (made once)."""
        self._ix0 = self.ix[0]
        self._iu_surge = self.iu[:, 0].copy()
        self._iu_rate = self.iu[:, 1].copy()
        self._ix_pitch = self.ix[1:, 2].copy()
        self._ig_obs_flat = self.ig_obs.ravel()
        sizes = (3, self.ig_dyn.size, self.N, self.N, self.N, self._ig_obs_flat.size)
        self._check_offsets = np.cumsum((0, *sizes[:-1]))


class SoftTranscription:
    """Eq. (9) with its obstacle, tightened pitch and terminal rows softened (least violation).

    Decision vector ``[x_0, u_0, ..., x_N, s_obs (N*M), s_pitch (N), s_term (_NT)]``: the
    hard transcription's layout (so ``ix``/``iu`` and the guesses are the same) followed by the
    slacks s >= 0. Dynamics, x_0, the input bounds and the untightened pitch bound
    |theta| <= theta_bar (13) stay hard (only the tightening margin of the pitch rows can be
    eaten: none for the preset, whose structural pitch radii are 0); each softened row gets its own
    slack and the objective adds ``weight * sum(s)`` to the scaled cost: an exact (L1) penalty,
    so when the hard problem is feasible and ``weight`` exceeds its multipliers the answer is
    the hard one with s = 0 (a test checks this). Rows: the gaps, obstacle rows
    ``dist - rr - position[i] + s >= 0``, pitch rows ``theta_i + s >= -b_i`` and
    ``theta_i - s <= b_i``, terminal rows ``row - s <= hi`` and ``row + s >= lo``.
    """

    def __init__(
        self,
        design: Design,
        position: Sequence[float] | np.ndarray,
        pitch: Sequence[float] | np.ndarray,
        max_circles: int,
        objective_scale: float,
        weight: float,
    ) -> None:
        import casadi as ca

        ocp = Ocp(design, position, pitch, max_circles, objective_scale)
        N, M = ocp.N, ocp.M
        self.N, self.M = N, M
        s_obs = ca.SX.sym("s_obs", N * M)
        s_pit = ca.SX.sym("s_pitch", N)
        s_term = ca.SX.sym("s_term", _NT)
        n_core = ocp.n_core
        w = ca.vertcat(*ocp.core, s_obs, s_pit, s_term)
        g_obs, g_pit = [], []
        for i in range(1, N + 1):
            for m in range(M):
                g_obs.append(ocp.clearance[i - 1][m] + s_obs[(i - 1) * M + m])
            g_pit += [ocp.X[i][2] + s_pit[i - 1], ocp.X[i][2] - s_pit[i - 1]]
        g_term = [ocp.terminal - s_term, ocp.terminal + s_term]
        g = ca.vertcat(*ocp.gaps, *g_obs, *g_pit, *g_term)
        slack_sum = ca.sum1(s_obs) + ca.sum1(s_pit) + ca.sum1(s_term)
        self.weight = float(weight)
        self.nlp = {"x": w, "p": ocp.p, "f": ocp.cost + self.weight * slack_sum, "g": g}
        self.nx = int(w.shape[0])
        self.ng = int(g.shape[0])
        self.n_core = n_core
        self.ix, self.iu = ocp.ix, ocp.iu
        self.is_obs = n_core + np.arange(N * M).reshape(N, M)
        self.is_pitch = n_core + N * M + np.arange(N)
        self.is_term = n_core + N * M + N + np.arange(_NT)
        r = 3 * N
        self.ig_obs = r + np.arange(N * M).reshape(N, M)
        r += N * M
        self.ig_pitch = r + np.arange(2 * N).reshape(N, 2)
        r += 2 * N
        self.ig_term_hi = r + np.arange(_NT)
        self.ig_term_lo = r + _NT + np.arange(_NT)
        self.gfun = ca.Function("rnmpc_soft_g", [w, ocp.p], [g])
        # the tightening margin may be eaten, the pitch bound (13) itself stays hard
        lbx, ubx = ocp.box(self.nx, np.full(N, ocp.limits.pitch_max))
        lbx[n_core:] = 0.0
        self.lbx, self.ubx = lbx, ubx
        lbg = np.zeros(self.ng)
        ubg = np.zeros(self.ng)
        lbg[self.ig_obs] = -_INF  # filled per call for the used slots
        ubg[self.ig_obs] = _INF
        b = ocp.tightened_pitch
        lbg[self.ig_pitch[:, 0]], ubg[self.ig_pitch[:, 0]] = -b, _INF
        lbg[self.ig_pitch[:, 1]], ubg[self.ig_pitch[:, 1]] = -_INF, b
        lbg[self.ig_term_hi], ubg[self.ig_term_hi] = -_INF, _INF  # filled when terminal is on
        lbg[self.ig_term_lo], ubg[self.ig_term_lo] = -_INF, _INF
        self.lbg, self.ubg = lbg, ubg

    def guess(self, hard_w: np.ndarray, p: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> np.ndarray:
        """A hard-layout guess extended by the slacks that make it feasible for the soft rows."""
        w = np.zeros(self.nx)
        w[: self.n_core] = hard_w[: self.n_core]
        (g,), _ = BufferedFunction.of(self.gfun)(w, p)
        viol = np.maximum(0.0, np.maximum(lbg - g, g - ubg))
        w[self.is_obs] = viol[self.ig_obs]
        w[self.is_pitch] = np.max(viol[self.ig_pitch], axis=1)
        w[self.is_term] = np.maximum(viol[self.ig_term_hi], viol[self.ig_term_lo])
        return w

    def slacks(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(obstacle (N, M), pitch (N,), terminal (_NT,)) slack values of a soft answer."""
        return w[self.is_obs], w[self.is_pitch], w[self.is_term]
