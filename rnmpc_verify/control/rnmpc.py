"""The robust NMPC of Eq. (9) in CasADi, with a checked fast solve and a fallback chain.

Symbols (DIGEST.md section 1; the model comes from :mod:`rnmpc_verify.model`, never retyped):

======================================  =========================================  =================================
paper                                    meaning                                    code
======================================  =========================================  =================================
x_hat(k+i|k), u(k+i|k) (6), (9)          predicted states / inputs, i = 0..N         ``plan`` (N+1, 3), ``plan_inputs`` (N, 2)
f(x, u) (5), (9c)                        nominal prediction model                   :func:`rnmpc_verify.model.nominal_casadi`
x_l = [x_l, z_l, theta_l] (10a)          target of the active leg                   ``Observation.target``
L = ||x - x_l||_Q^2 + ||u||_R^2 (10a)    stage cost                                 ``Q``, ``R`` of ``design.mpc``
V = ||x(k+N|k) - x_l||_P^2 (10b)         terminal cost                              ``P``
U (14)                                   surge in [u_min, u_bar], |q| <= q_bar      ``limits.surge_min/max``, ``limits.pitch_rate_max``
|theta| <= theta_bar (13)                pitch bound                                ``limits.pitch_max``
X_i = X ~ B_i (Remark 3), (9d)           tightened state set                        radii from :func:`rnmpc_verify.theory.lemma1.tightening_radii`
||p - p_o|| >= R + r_o + d_min (31)      obstacle-distance constraint               ``collision_radius``, ``Circle.radius``, ``safe_distance``
X_terminal (22)-(23), (9f)               terminal set                               ``terminal_constraint``; epsilon_f from :func:`rnmpc_verify.theory.eq23.terminal_parameters`
u*(k|k) (11)                             applied input                              ``ControlOutput.u``
======================================  =========================================  =================================

Transcription: multiple shooting, decision vector ``[x_0, u_0, x_1, u_1, ..., x_N]`` with x_0 fixed
by its bounds, gaps ``x_{i+1} - f(x_i, u_i) = 0``, objective scaled by 1/(lambda_max (N u_bar dt)^2).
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

Solvers (``solver=``, measured by ``benchmarks/bench_rnmpc.py``): ``"sqp_qrqp_codegen"`` (default:
CasADi ``sqpmethod`` with the ``qrqp`` active-set QP, exact Hessian convexified by eigenvalue
clipping, the whole solver generated as C, compiled and cached by :mod:`.codegen`),
``"sqp_daqp_codegen"``, ``"sqp_qrqp"``, ``"sqp_daqp"`` (CasADi's virtual machine), ``"ipopt"``,
``"fatrop"``. All are called through CasADi's zero-copy buffer interface (converting numpy
arguments costs more than the compiled solve). Every answer is checked against all constraints
(:meth:`_Transcription.check`, tolerance ``RNMPC_FEASIBILITY_TOL``) before it is used; an answer
that fails the check is never applied. The fallback chain (``fallbacks=``): ``"cold"`` (the same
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
``"safe_stop"``, ``"infeasible"``. ``solve_time_s`` is the wall time of the whole call.

The soft fallback is off by default because it was measured not to help (preset world, RNMPC
closed loop, heave_dynamics seeds 0-5 + constant, bang_bang, sinusoid worst-case heave; with the
climbing safe command either way): without it all 9 runs complete, none collides (3 dip below
d_min); with it 6 complete, 1 collides (seed 4) and 2 never finish (bang_bang, sinusoid: t_max).
The least-violation plan under the nominal model, which has no heave, is to stop (u = 0 moves
nothing, so it eats no more margin) with the pitch left free (it drifts to -theta_bar); the real
vehicle then hovers in front of the obstacle or sinks at w cos(theta). Accepting soft answers
only while they keep the untightened distance (``soft_within_margin=True``) was worse still (5
complete, 2 collide, 2 never finish).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..design import Design
from ..errors import DesignError
from ..model import nominal_casadi, nominal_numpy
from ..settings import RNMPC_FEASIBILITY_TOL
from .base import Circle, ControlOutput, Observation
from .codegen import BufferedFunction, casadi_include_dir, casadi_static_lib, compile_function
from .safe import safe_command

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
    "SoftReport",
]

_log = logging.getLogger(__name__)

SOLVERS = ("sqp_daqp_codegen", "sqp_qrqp_codegen", "sqp_daqp", "sqp_qrqp", "ipopt", "fatrop")
DEFAULT_SOLVER = "sqp_qrqp_codegen"
FALLBACKS = ("cold", "ipopt_warm", "ipopt_cold")
DEFAULT_FALLBACKS = ("cold", "ipopt_warm", "ipopt_cold")
TERMINAL_MODES = ("auto", "on", "off")
DEFAULT_TERMINAL = "auto"
DEFAULT_MAX_CIRCLES = 8
#: L1 weight of the soft fallback's slacks in the scaled objective (whose gradient is O(1) per
#: metre at the preset's distances): large enough to be exact, small enough for IPOPT
DEFAULT_SOFT_WEIGHT = 1e3
_BUCKETS = (2, 4)  # slot counts with their own solver, besides max_circles
_NT = 6  # terminal rows: V, two cone rows, -theta (z - z_l), x - x_l, theta
_INF = math.inf


# --------------------------------------------------------------------------- the plan check

@dataclass(frozen=True)
class PlanCheck:
    """Worst violation of each constraint of Eq. (9) by a plan (0 when satisfied; units as the constraint)."""

    initial: float       # |x_hat(k|k) - x_k| (9b)
    dynamics: float      # max |x_hat(i+1) - f(x_hat(i), u(i))| (9c)
    surge: float         # max violation of surge_min <= u <= surge_max (14) [m/s]
    pitch_rate: float    # max violation of |q| <= q_bar (14) [rad/s]
    pitch: float         # max violation of the tightened |theta_i| <= theta_bar - pitch[i] (9d) [rad]
    obstacle: float      # max violation of the tightened (31) over all circles and steps [m]
    terminal: float      # max violation of (22)-(23) when enforced, else 0
    finite: bool         # every number of the plan is finite
    tol: float

    @property
    def ok(self) -> bool:
        worst = max(self.initial, self.dynamics, self.surge, self.pitch_rate, self.pitch,
                    self.obstacle, self.terminal)
        return bool(self.finite and worst <= self.tol)

    def worst(self) -> tuple[str, float]:
        """The most violated constraint and by how much."""
        names = ("initial", "dynamics", "surge", "pitch_rate", "pitch", "obstacle", "terminal")
        vals = [getattr(self, n) for n in names]
        i = int(np.argmax(vals))
        return names[i], float(vals[i])


def check_plan(design: Design, plan: np.ndarray, inputs: np.ndarray, state: np.ndarray,
               circles: Sequence[Circle], position_radii: Sequence[float],
               pitch_radii: Sequence[float], target: Sequence[float] | None = None,
               epsilon_f: float | None = None, tol: float = RNMPC_FEASIBILITY_TOL) -> PlanCheck:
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
    th_bound = lim.pitch_max - np.asarray(pitch_radii, dtype=float)[1:n + 1]
    pitch = float(max(0.0, np.max(np.abs(plan[1:, 2]) - th_bound)))
    obstacle = 0.0
    if circles:
        c = np.array([[ci.x, ci.z, ci.radius] for ci in circles], dtype=float)
        d = np.hypot(plan[1:, None, 0] - c[None, :, 0], plan[1:, None, 1] - c[None, :, 1])
        need = (c[None, :, 2] + veh.collision_radius + mpc.safe_distance
                + np.asarray(position_radii, dtype=float)[1:n + 1, None])
        obstacle = float(max(0.0, np.max(need - d)))
    terminal = 0.0
    if epsilon_f is not None:
        if target is None:
            raise ValueError("check_plan: the terminal check needs the target x_l")
        rows, lo, hi = _terminal_rows_numpy(design, plan[-1], np.asarray(target, float), epsilon_f)
        terminal = float(max(0.0, np.max(lo - rows), np.max(rows - hi)))
    return PlanCheck(initial, dynamics, surge, rate, pitch, obstacle, terminal, True, tol)


def _terminal_rows_numpy(design: Design, xn: np.ndarray, tgt: np.ndarray, eps_f: float):
    P = np.array(design.mpc.P)
    e = xn - tgt
    rows = np.array([e @ P @ e, e[0] + 2 * e[1], e[0] - 2 * e[1], -xn[2] * e[1], e[0], xn[2]])
    lo, hi = _terminal_rows_bounds(design, eps_f)
    return rows, lo, hi


# --------------------------------------------------------------------------- the transcription

class _Ocp:
    """The parts of Eq. (9) that both transcriptions share, each formula written once.

    Symbols ``x{i}`` (3), ``u{i}`` (2) and the parameter ``p`` = [x_l, then per slot m the
    centre and r_o + R + d_min]; the scaled cost (10); the gaps x_{i+1} - f(x_i, u_i) (9c);
    the obstacle clearances dist(x_i, slot m) - rr_m - position[i] (31) for i = 1..N; the
    ``_NT`` terminal rows (22)-(23) at x_N; the core layout ``[x_0, u_0, ..., x_N]`` with its
    index maps and box. The transcriptions order these rows and add their own.
    """

    def __init__(self, design: Design, position: Sequence[float], pitch: Sequence[float],
                 max_circles: int, objective_scale: float) -> None:
        import casadi as ca

        mpc, lim = design.mpc, design.limits
        N, M = mpc.horizon, max_circles
        self.N, self.M, self.limits = N, M, lim
        f = nominal_casadi(mpc.dt)
        Q, R, P = mpc.weights()
        X = [ca.SX.sym(f"x{i}", 3) for i in range(N + 1)]
        U = [ca.SX.sym(f"u{i}", 2) for i in range(N)]
        p = ca.SX.sym("p", 3 + 3 * M)
        tgt = p[0:3]
        self.X, self.U, self.p = X, U, p
        self.core: list[Any] = []
        for i in range(N):
            self.core += [X[i], U[i]]
        self.core.append(X[N])
        self.n_core = 5 * N + 3
        cost = 0
        for i in range(N):
            e = X[i] - tgt
            cost += ca.bilin(ca.DM(Q), e, e) + ca.bilin(ca.DM(R), U[i], U[i])
        e = X[N] - tgt
        cost += ca.bilin(ca.DM(P), e, e)
        self.cost = objective_scale * cost
        self.gaps = [X[i + 1] - f(X[i], U[i]) for i in range(N)]
        self.clearance: list[list[Any]] = []  # [i - 1][m] for step i = 1..N, slot m
        for i in range(1, N + 1):
            rows = []
            for m in range(M):
                c = p[3 + 3 * m: 6 + 3 * m]
                # distance form (metres) scales better than the squared form; 1e-9 keeps sqrt smooth
                dist = ca.sqrt((X[i][0] - c[0]) ** 2 + (X[i][1] - c[1]) ** 2 + 1e-9)
                rows.append(dist - c[2] - float(position[i]))
            self.clearance.append(rows)
        self.terminal = ca.vertcat(ca.bilin(ca.DM(P), e, e), e[0] + 2 * e[1], e[0] - 2 * e[1],
                                   -X[N][2] * e[1], e[0], X[N][2])
        self.ix = np.array([[5 * i + j for j in range(3)] for i in range(N + 1)])
        self.iu = np.array([[5 * i + 3 + j for j in range(2)] for i in range(N)])
        #: theta_bar - pitch[i], i = 1..N: the tightened pitch bound (9d)
        self.tightened_pitch = lim.pitch_max - np.asarray(pitch, dtype=float)[1:N + 1]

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


class _Transcription:
    """The NLP of Eq. (9) as CasADi expressions, with index maps (built once per configuration)."""

    def __init__(self, design: Design, position: Sequence[float], pitch: Sequence[float],
                 max_circles: int, objective_scale: float) -> None:
        import casadi as ca

        ocp = _Ocp(design, position, pitch, max_circles, objective_scale)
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

    def pack(self, plan: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        w = np.empty(self.nx)
        w[self.ix.ravel()] = plan.ravel()
        w[self.iu.ravel()] = inputs.ravel()
        return w

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return w[self.ix], w[self.iu]

    def check(self, gfun: BufferedFunction, w: np.ndarray, p: np.ndarray, lbx: np.ndarray,
              ubx: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, x0: np.ndarray,
              terminal_on: bool, tol: float) -> PlanCheck:
        """:class:`PlanCheck` of a solver's answer: g re-evaluated at ``w``, rows grouped by constraint."""
        if not np.all(np.isfinite(w)):
            return PlanCheck(_INF, _INF, _INF, _INF, _INF, _INF, _INF, False, tol)
        (g,), _ = gfun(w, p)
        lo = np.maximum(lbx - w, w - ubx)  # > 0 where a bound is violated
        dyn = float(np.max(np.abs(g[self.ig_dyn])))
        obs = lbg[self.ig_obs] - g[self.ig_obs]
        term = 0.0
        if terminal_on:
            t = self.ig_term
            term = float(max(0.0, np.max(lbg[t] - g[t]), np.max(g[t] - ubg[t])))
        return PlanCheck(
            initial=float(np.max(np.abs(w[self.ix[0]] - x0))), dynamics=dyn,
            surge=float(max(0.0, np.max(lo[self.iu[:, 0]]))),
            pitch_rate=float(max(0.0, np.max(lo[self.iu[:, 1]]))),
            pitch=float(max(0.0, np.max(lo[self.ix[1:, 2]]))),
            obstacle=float(max(0.0, np.max(obs))), terminal=term,
            finite=bool(np.all(np.isfinite(g))), tol=tol)


class _SoftTranscription:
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

    def __init__(self, design: Design, position: Sequence[float], pitch: Sequence[float],
                 max_circles: int, objective_scale: float, weight: float) -> None:
        import casadi as ca

        ocp = _Ocp(design, position, pitch, max_circles, objective_scale)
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
        w[:self.n_core] = hard_w[:self.n_core]
        (g,), _ = BufferedFunction.of(self.gfun)(w, p)
        viol = np.maximum(0.0, np.maximum(lbg - g, g - ubg))
        w[self.is_obs] = viol[self.ig_obs]
        w[self.is_pitch] = np.max(viol[self.ig_pitch], axis=1)
        w[self.is_term] = np.maximum(viol[self.ig_term_hi], viol[self.ig_term_lo])
        return w

    def slacks(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(obstacle (N, M), pitch (N,), terminal (_NT,)) slack values of a soft answer."""
        return w[self.is_obs], w[self.is_pitch], w[self.is_term]


@dataclass(frozen=True)
class SoftReport:
    """What a least-violation (soft) answer violates, checked on the plan, and its slacks.

    Violations are re-computed from the plan against the hard constraints (tightened, in their
    units: m, rad; terminal in the units of its rows), over every circle (also those past the
    solver's slots); slacks are the solver's own values. ``ok`` is False when the hard parts
    (x_0, dynamics, input bounds) fail or a slack does not cover its violation: such an answer
    is never applied.
    """

    obstacle: float             # worst tightened obstacle-distance violation [m]
    pitch: float                # worst tightened pitch violation [rad]
    terminal: float             # worst terminal-row violation (0 when not enforced)
    obstacle_untightened: float # worst violation of ||p - p_o|| >= R + r_o + d_min alone [m]
    slack_obstacle: float       # largest obstacle slack [m]
    slack_pitch: float          # largest pitch slack [rad]
    slack_terminal: float       # largest terminal slack
    slack_sum: float            # sum of all slacks (the L1 penalty's argument)
    initial: float              # |x_hat(k|k) - x_k|
    dynamics: float             # max gap violation
    inputs: float               # max input-bound violation (before any clipping)
    weight: float               # penalty weight
    ok: bool
    reason: str                 # why not ok ("" when ok)

    def describe(self) -> str:
        return (f"violates obstacle {self.obstacle:.3g} m (untightened {self.obstacle_untightened:.3g} m), "
                f"pitch {self.pitch:.3g} rad, terminal {self.terminal:.3g}; slacks max obstacle "
                f"{self.slack_obstacle:.3g}, pitch {self.slack_pitch:.3g}, terminal "
                f"{self.slack_terminal:.3g}, sum {self.slack_sum:.3g} (L1 weight {self.weight:g})")


_SOLVER_CACHE: dict[tuple, tuple[Any, str]] = {}
_TRANSCRIPTIONS: dict[tuple, _Transcription] = {}


def _sqp_options(qp: str = "qrqp") -> dict[str, Any]:
    qopts: dict[str, Any] = {"error_on_fail": False}
    if qp == "qrqp":
        qopts |= {"print_iter": False, "print_header": False, "print_info": False}
    return {
        "qpsol": qp,
        "qpsol_options": qopts,
        "convexify_strategy": "eigen-clip",
        "max_iter": 40,
        "tol_pr": 1e-8,
        "tol_du": 1e-6,
        "print_header": False, "print_iteration": False, "print_status": False,
        "print_time": False, "error_on_fail": False,
    }


def _ipopt_options() -> dict[str, Any]:
    return {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
            "ipopt.max_iter": 100, "ipopt.constr_viol_tol": 1e-8, "ipopt.tol": 1e-8,
            "error_on_fail": False}


def _build_solver(tr: _Transcription, kind: str, key: tuple, compiler: str | None) -> tuple[Any, str]:
    """A solver Function for ``kind``, built once per process and configuration; (function, note)."""
    import casadi as ca

    ck = key + (kind, compiler)
    if ck in _SOLVER_CACHE:
        return _SOLVER_CACHE[ck]
    note = ""
    if kind.startswith("sqp_"):
        qp = kind.split("_")[1]
        name = f"rnmpc_sqp_{qp}"
        fn = ca.nlpsol(name, "sqpmethod", tr.nlp, _sqp_options(qp))
        if kind.endswith("_codegen"):
            inc: tuple[str, ...] = ()
            link: tuple[str, ...] = ()
            if qp == "daqp":
                # the generated daqp solver includes daqp's headers and links its static library,
                # both shipped in the CasADi wheel; the .so is then self-contained
                lib = casadi_static_lib("libdaqpstat.a")
                inc, link = (str(casadi_include_dir()),), ((str(lib),) if lib else ("-ldaqp",))
            res = compile_function(fn, name, compiler=compiler, include_dirs=inc, link=link)
            fn, note = res.function, res.note
            if not res.compiled:
                note = "codegen_unavailable: " + note
    elif kind in ("ipopt", "ipopt_warm", "ipopt_cold"):
        fn = ca.nlpsol("rnmpc_ipopt", "ipopt", tr.nlp, _ipopt_options())
        kind = "ipopt"
    elif kind == "fatrop":
        # fatrop needs the stage structure spelled out: rows per stage are the gap, then the
        # stage's own constraints (see _Transcription); x_N carries the terminal rows too
        fn = ca.nlpsol("rnmpc_fatrop", "fatrop", tr.nlp,
                       {"structure_detection": "manual", "N": tr.N, "nx": [3] * (tr.N + 1),
                        "nu": [2] * tr.N + [0],
                        "ng": [0] + [tr.M] * (tr.N - 1) + [tr.M + _NT],
                        "equality": tr.equality, "fatrop.print_level": 0, "print_time": False,
                        "error_on_fail": False, "fatrop.tol": 1e-8})
    else:
        raise DesignError(f"RNMPC: unknown solver {kind!r}; choose one of {SOLVERS}")
    _SOLVER_CACHE[ck] = (fn, note)
    return fn, note


# --------------------------------------------------------------------------- the controller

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
        :func:`rnmpc_verify.theory.lemma1.tightening_radii` (tests, sensitivity studies).
    terminal : terminal ingredients (``epsilon``, ``epsilon_f``, ``admissible``, ``reason``) to use
        instead of :func:`rnmpc_verify.theory.eq23.terminal_parameters`.
    compiler : "auto" (``$CC``, gcc, cc or clang) or None (never compile: CasADi's own evaluation).
    soft_fallback : try the least-violation problem (:class:`_SoftTranscription`, IPOPT) after
        every hard solve failed, before the shifted plan and the safe command. Off by default:
        measured on the preset scenario it does not help (see the module docstring).
    soft_weight : its L1 penalty weight (default :data:`DEFAULT_SOFT_WEIGHT`).
    soft_within_margin : use a soft answer only while its plan keeps the untightened distance
        R + r_o + d_min (it may eat the tightening margin of Lemma 1, not d_min itself);
        otherwise it is rejected with an event and the chain goes on.

    Each output's ``events`` say what happened beyond a plain solve: a compile or cache load, the
    terminal constraint switching on or off, a rejected or failed solve and the fallback used,
    circles past ``max_circles``, an infeasible tightening.
    """

    def __init__(self, design: Design, reading: str = "structural",
                 terminal_constraint: str = DEFAULT_TERMINAL, solver: str = DEFAULT_SOLVER,
                 fallbacks: Sequence[str] = DEFAULT_FALLBACKS,
                 max_circles: int = DEFAULT_MAX_CIRCLES, tightening: Any = None,
                 terminal: Any = None, compiler: str | None = "auto",
                 soft_fallback: bool = False, soft_weight: float = DEFAULT_SOFT_WEIGHT,
                 soft_within_margin: bool = False) -> None:
        if reading not in ("structural", "literal"):
            raise DesignError(f"RNMPC: reading must be 'structural' or 'literal', got {reading!r}")
        if terminal_constraint not in TERMINAL_MODES:
            raise DesignError(f"RNMPC: terminal_constraint must be one of {TERMINAL_MODES}, "
                              f"got {terminal_constraint!r}")
        if solver not in SOLVERS:
            raise DesignError(f"RNMPC: solver must be one of {SOLVERS}, got {solver!r}")
        bad = [f for f in fallbacks if f not in FALLBACKS]
        if bad:
            raise DesignError(f"RNMPC: unknown fallback(s) {bad}; choose from {FALLBACKS}")
        if not (isinstance(max_circles, int) and max_circles >= 1):
            raise DesignError(f"RNMPC: max_circles must be a positive integer, got {max_circles!r}")
        if not (soft_weight > 0 and math.isfinite(soft_weight)):
            raise DesignError(f"RNMPC: soft_weight must be a finite number > 0, got {soft_weight!r}")
        self.soft_fallback = bool(soft_fallback)
        self.soft_weight = float(soft_weight)
        self.soft_within_margin = bool(soft_within_margin)
        #: the :class:`SoftReport` of the latest soft answer (None until one is used)
        self.last_soft: SoftReport | None = None
        self.design = design
        self.reading = reading
        self.terminal_mode = terminal_constraint
        self.solver = solver
        self.fallbacks = tuple(fallbacks)
        self.max_circles = max_circles
        self.compiler = compiler
        N = design.mpc.horizon
        if tightening is None:
            from ..theory.lemma1 import tightening_radii
            tightening = tightening_radii(design, reading)
        if terminal is None:
            from ..theory.eq23 import terminal_parameters
            terminal = terminal_parameters(design, reading)
        self.tightening = tightening
        self.terminal = terminal
        pos = np.asarray(tightening.position, dtype=float)
        pit = np.asarray(tightening.pitch, dtype=float)
        if pos.shape != (N + 1,) or pit.shape != (N + 1,):
            raise DesignError(f"RNMPC: tightening radii must have N + 1 = {N + 1} entries, got "
                              f"{pos.shape} and {pit.shape}")
        self.position_radii = pos
        self.pitch_radii = pit
        self.infeasible_reason = self._emptiness(pos, pit)
        eps_f = getattr(terminal, "epsilon_f", None)
        eps = getattr(terminal, "epsilon", None)
        self._terminal_ok = (bool(getattr(terminal, "admissible", False)) and eps_f is not None
                             and eps is not None and math.isfinite(eps_f) and math.isfinite(eps))
        if terminal_constraint == "on" and self.infeasible_reason is None and eps_f is None:
            self.infeasible_reason = ("terminal constraint (22)-(23) requested but no epsilon_f "
                                      f"exists: {getattr(terminal, 'reason', '')}")
        self._eps = float(eps) if eps is not None else math.nan
        self._eps_f = float(eps_f) if eps_f is not None else math.nan
        lim = design.limits
        self._reach = N * lim.surge_max * design.mpc.dt
        self._rr_base = design.vehicle.collision_radius + design.mpc.safe_distance
        self._pos_max = float(np.max(pos[1:])) if N >= 1 else 0.0
        # solvers for a few slot counts: a QP with 40 idle rows costs ~40% more than one with 10
        self.buckets = tuple(sorted({min(b, max_circles) for b in _BUCKETS} | {max_circles}))
        self._trs: dict[int, _Transcription] = {}
        self._soft_trs: dict[int, _SoftTranscription] = {}
        self._gfuns: dict[int, BufferedFunction] = {}
        self._bucket = -1
        self._fns: dict[tuple[str, int], BufferedFunction] = {}
        self._notes: list[str] = []
        self._forced: dict[str, int] = {}
        self._roller: BufferedFunction | None = None
        self.reset()

    # ---- protocol
    def reset(self) -> None:
        """Forget the previous plan (the next call starts cold)."""
        self._prev_inputs: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self._lam_g: np.ndarray | None = None
        self._shift = 0
        self._terminal_on: bool | None = None

    def force_failures(self, count: int = 1, stage: str | tuple[str, ...] = "all") -> None:
        """Make the next ``count`` calls treat ``stage`` as failed: ``"all"``, the solver's name,
        a fallback's name, or a tuple of those. A test hook for the fallback chain."""
        if not (isinstance(count, int) and count >= 1):
            raise ValueError(f"force_failures: count must be a positive integer, got {count!r}")
        stages = (stage,) if isinstance(stage, str) else tuple(stage)
        self._forced[stages] = self._forced.get(stages, 0) + count

    def __call__(self, obs: Observation) -> ControlOutput:
        t0 = time.perf_counter()
        x0 = np.asarray(obs.state, dtype=float).reshape(3)
        events: list[str] = []
        if self.infeasible_reason is not None:
            plan, inputs = self._safe_plan(x0)
            events.append(f"infeasible: {self.infeasible_reason}")
            return ControlOutput(inputs[0].copy(), "infeasible", time.perf_counter() - t0,
                                 plan, inputs, tuple(events))
        tgt = np.asarray(obs.target, dtype=float).reshape(3)
        if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(tgt))):
            # nothing to optimise from: the safe command at the measured pitch (if it is finite,
            # else hold the pitch at the slowest surge), held over the horizon
            N = self.design.mpc.horizon
            inputs = np.tile(safe_command(self.design, float(x0[2])), (N, 1))
            plan = np.tile(x0, (N + 1, 1))
            events.append(f"invalid_observation: state {x0.tolist()} / target {tgt.tolist()} "
                          "not finite; safe command")
            return ControlOutput(inputs[0].copy(), "safe_stop", time.perf_counter() - t0, plan,
                                 inputs, tuple(events))
        circles = obs.circles
        bad = [c for c in circles if not (math.isfinite(c.x) and math.isfinite(c.z)
                                          and c.radius >= 0 and math.isfinite(c.radius))]
        if bad:
            events.append(f"invalid_circles: dropped {len(bad)} with a non-finite centre or "
                          f"a negative or non-finite radius, e.g. {bad[0]}")
            circles = tuple(c for c in circles if c not in bad)
        relevant, extra = self._select_circles(x0, circles, events)
        M = next(b for b in self.buckets if b >= len(relevant))
        if M != self._bucket:  # multipliers belong to one slot count
            self._lam_x = self._lam_g = None
            self._bucket = M
        tr = self._transcription(M)
        self._function(self.solver, M)  # first use compiles (or loads the cache); its note goes out now
        if self._notes:
            events += self._notes
            self._notes = []
        p, lbg, ubg = self._parameters(tr, x0, tgt, relevant)
        terminal_on = self._terminal_decision(x0, tgt, events)
        if terminal_on:
            lbg[tr.ig_term], ubg[tr.ig_term] = _terminal_rows_bounds(self.design, self._eps_f)
        lbx, ubx = tr.lbx.copy(), tr.ubx.copy()
        lbx[tr.ix[0]] = x0
        ubx[tr.ix[0]] = x0
        forced = self._take_forced()
        result = None
        for k, stage in enumerate((self.solver, *self.fallbacks)):
            if forced is not None and ("all" in forced or stage in forced):
                events.append(f"solve_failed:{stage}: forced failure (test hook)")
                continue
            cold = stage in ("cold", "ipopt_cold")
            w0 = self._stop_guess(tr, x0) if cold else self._warm_guess(tr, x0)
            first = k == 0
            fn_stage = self.solver if stage == "cold" else stage
            sol = self._solve(fn_stage, M, w0, p, lbx, ubx, lbg, ubg,
                              self._lam_x if first else None, self._lam_g if first else None)
            if sol is None:
                events.append(f"solve_failed:{stage}: solver returned non-finite values")
                continue
            w, lam_x, lam_g = sol
            chk = tr.check(self._gfuns[M], w, p, lbx, ubx, lbg, ubg, x0, terminal_on,
                           RNMPC_FEASIBILITY_TOL)
            if chk.ok and extra:
                plan, inputs = tr.unpack(w)
                chk = check_plan(self.design, plan, inputs, x0, extra, self.position_radii,
                                 self.pitch_radii)
            if not chk.ok:
                name, val = chk.worst()
                events.append(f"solve_rejected:{stage}: {name} violated by {val:.3g}")
                continue
            if k > 0:
                events.append(f"fallback:{stage}")
            keep = fn_stage == self.solver  # multipliers of the primary solver's own problem
            result = (w, lam_x if keep else None, lam_g if keep else None)
            break
        if result is not None:
            w, lam_x, lam_g = result
            plan, inputs = tr.unpack(w)
            inputs = _clip_inputs(inputs, self.design.limits)
            self._prev_inputs = inputs
            self._lam_x, self._lam_g = lam_x, lam_g
            self._shift = 0
            return ControlOutput(inputs[0].copy(), "ok", time.perf_counter() - t0, plan,
                                 inputs, tuple(events))
        if self.soft_fallback:
            if forced is not None and ("all" in forced or "soft" in forced):
                events.append("solve_failed:soft: forced failure (test hook)")
            else:
                soft = self._soft_fallback(tr, M, x0, p, lbg, terminal_on, circles, events)
                if soft is not None:
                    plan, inputs, rep = soft
                    self._prev_inputs = inputs
                    self._lam_x = self._lam_g = None
                    self._shift = 0
                    self.last_soft = rep
                    events += ["fallback:soft", "soft: least-violation answer, " + rep.describe()]
                    return ControlOutput(inputs[0].copy(), "soft", time.perf_counter() - t0, plan,
                                         inputs, tuple(events))
        shifted = self._shifted_fallback(x0, circles)
        if shifted is not None:
            plan, inputs = shifted
            self._shift += 1
            self._prev_inputs = inputs
            self._lam_x = self._lam_g = None
            events.append("fallback:shifted_plan")
            return ControlOutput(inputs[0].copy(), "shifted_plan", time.perf_counter() - t0,
                                 plan, inputs, tuple(events))
        plan, inputs = self._safe_plan(x0)
        self.reset()
        self._terminal_on = terminal_on
        events.append("fallback:safe_stop")
        return ControlOutput(inputs[0].copy(), "safe_stop", time.perf_counter() - t0, plan,
                             inputs, tuple(events))

    # ---- pieces
    def _emptiness(self, pos: np.ndarray, pit: np.ndarray) -> str | None:
        theta_bar = self.design.limits.pitch_max
        N = self.design.mpc.horizon
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(pit))):
            return f"{self.reading} tightening radii are not finite: position {pos}, pitch {pit}"
        for i in range(1, N + 1):
            if pit[i] > theta_bar:
                return (f"{self.reading} reading: tightened pitch set X_{i} is empty "
                        f"(radius {pit[i]:.6g} > theta_bar = {theta_bar:.6g} rad)")
        return None

    def prepare(self) -> tuple[str, ...]:
        """Build (compile or load) the primary solver for every slot count now, not at first need;
        returns the notes (what was compiled, loaded or fell back)."""
        if self.infeasible_reason is not None:
            return ()
        for M in self.buckets:
            self._transcription(M)
            self._function(self.solver, M)
        notes, self._notes = tuple(self._notes), []
        return notes

    def _transcription(self, M: int) -> _Transcription:
        tr = self._trs.get(M)
        if tr is None:
            key = self._key(M)
            tr = _TRANSCRIPTIONS.get(key)
            if tr is None:
                tr = _Transcription(self.design, self.position_radii, self.pitch_radii, M,
                                    self._objective_scale())
                _TRANSCRIPTIONS[key] = tr
            self._trs[M] = tr
            self._gfuns[M] = BufferedFunction.of(tr.gfun)
        return tr

    def _objective_scale(self) -> float:
        d = self.design
        return 1.0 / (max(np.linalg.eigvalsh(np.array(d.mpc.P)).max(),
                          np.linalg.eigvalsh(np.array(d.mpc.Q)).max())
                      * max(self._reach, 1.0) ** 2)

    def _key(self, M: int) -> tuple:
        d = self.design
        return (repr(d.mpc), repr(d.limits), repr(d.terminal), tuple(self.position_radii),
                tuple(self.pitch_radii), M)

    def _function(self, stage: str, M: int) -> BufferedFunction:
        bf = self._fns.get((stage, M))
        if bf is None:
            fn, note = _build_solver(self._transcription(M), stage, self._key(M), self.compiler)
            bf = BufferedFunction.of(fn)
            self._fns[(stage, M)] = bf
            if note:
                _log.info(note)
                self._notes.append(note)
        return bf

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
            events.append(f"circle_slots_full: {len(relevant)} reachable circles, the nearest "
                          f"{M} constrain the solver, the rest only the check of its answer; "
                          "raise max_circles to constrain all")
            extra = tuple(c for _, c, _ in relevant[M:])
            relevant = relevant[:M]
        return relevant, extra

    def _parameters(self, tr, x0, tgt, relevant):
        M = tr.M
        p = np.zeros(3 + 3 * M)
        p[0:3] = tgt
        lbg, ubg = tr.lbg.copy(), tr.ubg.copy()
        for m in range(M):
            if m < len(relevant):
                _, c, rr = relevant[m]
                p[3 + 3 * m: 6 + 3 * m] = (c.x, c.z, rr)
                lbg[tr.ig_obs[:, m]] = 0.0
            else:
                # an unused slot: far away, and its rows are free (-inf, inf)
                p[3 + 3 * m: 6 + 3 * m] = (x0[0] + 1e5, x0[1], 0.0)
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
            why = (f"target {dist:.1f} m away, horizon reach {self._reach:.1f} m + epsilon "
                   f"{self._eps:.3g} m")
        if on != self._terminal_on:
            events.append(f"terminal_constraint:{'on' if on else 'off'} ({why})")
            self._terminal_on = on
        return on

    def _warm_guess(self, tr: _Transcription, x0: np.ndarray) -> np.ndarray:
        """The previous plan shifted by one step, re-rolled from x0 (dynamically consistent)."""
        N = self.design.mpc.horizon
        if self._prev_inputs is not None:
            u = np.vstack([self._prev_inputs[1:], self._prev_inputs[-1:]])
        else:
            lim = self.design.limits
            u = np.tile([lim.surge_max, 0.0], (N, 1))
        return tr.pack(self._roll(x0, u), u)

    def _stop_guess(self, tr: _Transcription, x0: np.ndarray) -> np.ndarray:
        N = self.design.mpc.horizon
        u = np.tile([self.design.limits.surge_min, 0.0], (N, 1))
        return tr.pack(self._roll(x0, u), u)

    def _roll(self, x0: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        # one CasADi call for the N-step nominal rollout of Eq. (6)
        if self._roller is None:
            N = self.design.mpc.horizon
            self._roller = BufferedFunction.of(_roller(self.design.mpc.dt, N))
        (xs,), _ = self._roller(x0, inputs)  # column-major: inputs (N, 2) row-major = (2, N) cols
        return np.vstack([x0[None, :], xs.reshape(-1, 3)])

    def _take_forced(self) -> tuple[str, ...] | None:
        for stage, n in list(self._forced.items()):
            if n > 0:
                if n == 1:
                    del self._forced[stage]
                else:
                    self._forced[stage] = n - 1
                return stage
        return None

    def _solve(self, stage, M, w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g):
        fn = self._function(stage, M)
        try:
            (w, _f, _g, lx, lg, _lp), _ret = fn(w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g)
        except RuntimeError as exc:  # a CasADi error is a failed solve, never a crash
            _log.debug("RNMPC %s raised: %s", stage, exc)
            return None
        if not np.all(np.isfinite(w)):
            return None
        return w, lx, lg

    def _soft_transcription(self, M: int) -> _SoftTranscription:
        st = self._soft_trs.get(M)
        if st is None:
            key = self._key(M) + ("soft", self.soft_weight)
            st = _TRANSCRIPTIONS.get(key)
            if st is None:
                st = _SoftTranscription(self.design, self.position_radii, self.pitch_radii, M,
                                        self._objective_scale(), self.soft_weight)
                _TRANSCRIPTIONS[key] = st
            self._soft_trs[M] = st
        return st

    def _soft_fallback(self, tr, M, x0, p, lbg_hard, terminal_on, circles, events):
        """The least-violation answer (IPOPT, warm then cold guess), checked; (plan, inputs,
        report) or None with an event per rejected try."""
        st = self._soft_transcription(M)
        key = self._key(M) + ("soft", self.soft_weight)
        if ("soft", M) not in self._fns:
            fn, _ = _build_solver(st, "ipopt", key, None)  # built once; IPOPT is not generated
            self._fns[("soft", M)] = BufferedFunction.of(fn)
        fn = self._fns[("soft", M)]
        lbx, ubx = st.lbx.copy(), st.ubx.copy()
        lbx[st.ix[0]] = x0
        ubx[st.ix[0]] = x0
        lbg, ubg = st.lbg.copy(), st.ubg.copy()
        lbg[st.ig_obs] = lbg_hard[tr.ig_obs]  # used slots: 0, idle slots: -inf
        if terminal_on:
            lo, hi = _terminal_rows_bounds(self.design, self._eps_f)
            ubg[st.ig_term_hi], lbg[st.ig_term_lo] = hi, lo
        for how, guess in (("warm", self._warm_guess(tr, x0)), ("cold", self._stop_guess(tr, x0))):
            w0 = st.guess(guess, p, lbg, ubg)
            try:
                (w, *_), _ret = fn(w0, p, lbx, ubx, lbg, ubg, None, None)
            except RuntimeError as exc:
                events.append(f"soft_failed:{how}: {exc}")
                continue
            rep = self._soft_check(st, w, p, lbx, ubx, lbg, ubg, x0, circles, terminal_on)
            if rep.ok:
                plan, inputs = w[st.ix], _clip_inputs(w[st.iu], self.design.limits)
                return plan, inputs, rep
            events.append(f"soft_rejected:{how}: {rep.reason}")
        return None

    def _soft_check(self, st, w, p, lbx, ubx, lbg, ubg, x0, circles, terminal_on) -> SoftReport:
        """Re-check a soft answer: hard parts exactly (x_0, dynamics, input bounds), every soft row
        covered by its slack, and the true violations of the hard constraints from the plan."""
        tol = RNMPC_FEASIBILITY_TOL
        nan = math.nan
        if not np.all(np.isfinite(w)):
            return SoftReport(*([nan] * 11), self.soft_weight, False, "non-finite answer")
        (g,), _ = BufferedFunction.of(st.gfun)(w, p)
        N = st.N
        plan, inputs = w[st.ix], w[st.iu]
        initial = float(np.max(np.abs(plan[0] - x0)))
        dynamics = float(np.max(np.abs(g[:3 * N])))
        out = np.maximum(lbx - w, w - ubx)
        inp = float(max(0.0, np.max(out[st.iu])))
        bounds = float(max(0.0, np.max(out)))  # slacks >= 0 and |theta| <= theta_bar too
        rows = float(max(0.0, np.max(np.maximum(lbg - g, g - ubg)[3 * N:])))
        s_obs, s_pit, s_term = st.slacks(w)
        eps_f = self._eps_f if terminal_on else None
        chk = check_plan(self.design, plan, inputs, x0, circles, self.position_radii,
                         self.pitch_radii, target=p[0:3], epsilon_f=eps_f, tol=tol)
        zeros = np.zeros(N + 1)
        raw = check_plan(self.design, plan, inputs, x0, circles, zeros, zeros, tol=tol)
        why = []
        if initial > tol or dynamics > tol:
            why.append(f"x_0/dynamics violated by {max(initial, dynamics):.3g}")
        if inp > tol:
            why.append(f"input bounds violated by {inp:.3g}")
        if bounds > tol:
            why.append(f"slack or pitch bounds violated by {bounds:.3g}")
        if rows > tol:
            why.append(f"a soft row is not covered by its slack (by {rows:.3g})")
        if self.soft_within_margin and raw.obstacle > tol:
            why.append(f"it eats past the tightening margin: R + r_o + d_min violated by "
                       f"{raw.obstacle:.3g} m")
        return SoftReport(
            obstacle=chk.obstacle, pitch=chk.pitch, terminal=chk.terminal,
            obstacle_untightened=raw.obstacle,
            # IPOPT's interior answer sits ~1e-8 inside s >= 0: reported clipped at 0
            slack_obstacle=max(0.0, float(np.max(s_obs))) if s_obs.size else 0.0,
            slack_pitch=max(0.0, float(np.max(s_pit))) if s_pit.size else 0.0,
            slack_terminal=max(0.0, float(np.max(s_term))),
            slack_sum=float(np.sum(np.maximum(w[st.n_core:], 0.0))),
            initial=initial, dynamics=dynamics, inputs=inp, weight=self.soft_weight,
            ok=not why, reason="; ".join(why))

    def _shifted_fallback(self, x0, circles):
        """The previous plan's remaining inputs, re-rolled from x0, padded with the safe command;
        used only while it clears every circle by the untightened distance and the pitch bound."""
        if self._prev_inputs is None or self._shift + 1 >= self.design.mpc.horizon:
            return None
        N, dt = self.design.mpc.horizon, self.design.mpc.dt
        rest = _clip_inputs(self._prev_inputs[1:], self.design.limits)
        plan = np.empty((N + 1, 3))
        inputs = np.empty((N, 2))
        plan[0] = x0
        for i in range(N):  # the remaining inputs, then the safe command from the rolled state
            inputs[i] = rest[i] if i < rest.shape[0] else safe_command(self.design, plan[i, 2])
            plan[i + 1] = nominal_numpy(plan[i], inputs[i], dt)
        zeros = np.zeros(N + 1)
        chk = check_plan(self.design, plan, inputs, x0, circles, zeros, zeros)
        return (plan, inputs) if chk.ok else None

    def _safe_plan(self, x0):
        """:func:`.safe.safe_command` (pitch up at q_bar until theta_bar, the slowest surge that
        climbs against the worst heave) at each step, rolled out on the nominal model."""
        N = self.design.mpc.horizon
        dt = self.design.mpc.dt
        plan = np.empty((N + 1, 3))
        inputs = np.empty((N, 2))
        plan[0] = x0
        for i in range(N):
            inputs[i] = safe_command(self.design, float(plan[i, 2]))
            plan[i + 1] = nominal_numpy(plan[i], inputs[i], dt)
        return plan, inputs


_ROLLERS: dict[tuple[float, int], Any] = {}


def _roller(dt: float, N: int) -> Any:
    """``x0[3], U[2, N] -> X[3, N]``: N steps of the nominal map of Eq. (5)."""
    if (dt, N) not in _ROLLERS:
        _ROLLERS[(dt, N)] = nominal_casadi(dt).mapaccum(N)
    return _ROLLERS[(dt, N)]


def _terminal_rows_bounds(design: Design, eps_f: float) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the terminal rows [V, x-x_l+2(z-z_l), x-x_l-2(z-z_l), -theta(z-z_l), x-x_l, theta]."""
    tp = design.terminal.pitch_max
    lo = np.array([-_INF] * 5 + [-tp])
    hi = np.array([eps_f, 0.0, 0.0, 0.0, 0.0, tp])
    return lo, hi


def _clip_inputs(inputs: np.ndarray, lim) -> np.ndarray:
    out = np.array(inputs, dtype=float, copy=True)
    out[:, 0] = np.clip(out[:, 0], lim.surge_min, lim.surge_max)
    out[:, 1] = np.clip(out[:, 1], -lim.pitch_rate_max, lim.pitch_rate_max)
    return out
