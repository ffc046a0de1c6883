"""Runtime property checks: Lemma 1 on one sequence, a closed loop against d_min and U, realised
states against earlier plans. Each returns a frozen result with per-step residuals. No
hypothesis needed (see :mod:`.strategies` for the generators).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache
from typing import Any

import numpy as np

from .. import model
from ..design import Design
from ..errors import SimulationError
from ..lambdified import lambdify
from ..settings import PROPERTY_CHECK_TOL, READINGS

__all__ = [
    "sequence_disturbance",
    "PlantError",
    "PredictionErrorCheck",
    "prediction_error_check",
    "ClosedLoopCheck",
    "closed_loop_check",
    "PlanContainmentCheck",
    "plan_containment_check",
    "run_closed_loop",
]


def sequence_disturbance(design: Design, values: Sequence[float]) -> Any:
    """The heave samples ``values`` as a :class:`~rnmpc_verify.sim.disturbance.Disturbance`
    (kind ``sequence``, each held for dt, the last held on), w_bar recorded as its bound."""
    from ..sim import Disturbance

    v = tuple(float(w) for w in np.asarray(values, dtype=float).reshape(-1))
    if not v or not all(math.isfinite(w) for w in v):
        raise SimulationError(f"a heave sequence needs at least one finite value; got {values!r}")
    return Disturbance(
        kind="sequence",
        amplitude=max(abs(w) for w in v),
        dt=design.mpc.dt,
        values=v,
        bound=design.limits.heave_max,
    )


# =========================================================================== prediction error


@cache
def _euler_fn() -> Callable[..., Any]:
    """Eq. (4), lambdified once from ``model.euler_step()``."""
    return lambdify(
        (*model.X_SYM, *model.U_SYM, model.W_SYM, model.DT_SYM), list(model.euler_step()), modules="math"
    )


def _tol(radius: float, error: float) -> float:
    return PROPERTY_CHECK_TOL * max(1.0, abs(radius), abs(error))


@dataclass(frozen=True)
class PlantError:
    """One plant's deviation from the nominal prediction, step i = 0..n, against the radii."""

    plant: str  # "euler" (Eq. 4) or "continuous" (Eq. 2, RK4 sub-steps)
    states: tuple[tuple[float, float, float], ...]  # plant states x_i, i = 0..n
    error_position: tuple[float, ...]  # ||p_i - p_hat_i|| [m]
    error_pitch: tuple[float, ...]  # |theta_i - theta_hat_i| [rad]
    error_norm: tuple[float, ...]  # ||x_i - x_hat_i|| (mixed units, as the paper's ball)
    residual: tuple[float, ...]  # the reading's radius minus error (see the module docstring)
    tolerance: tuple[float, ...]  # round-off allowance per step

    @property
    def margin(self) -> float:
        """Smallest residual (> 0: the bound holds with this room)."""
        return float(min(self.residual))

    @property
    def violations(self) -> tuple[tuple[int, float], ...]:
        """(step, residual) of every step beyond the round-off allowance."""
        pairs = zip(self.residual, self.tolerance, strict=False)
        return tuple((i, r) for i, (r, t) in enumerate(pairs) if r < -t)

    @property
    def holds(self) -> bool:
        return not self.violations


@dataclass(frozen=True)
class PredictionErrorCheck:
    """Lemma 1 on one sequence: the Euler and the continuous plant against the nominal prediction."""

    reading: str
    radius_position: tuple[float, ...]  # i = 0..n
    radius_pitch: tuple[float, ...]
    nominal: tuple[tuple[float, float, float], ...]  # x_hat_i of Eq. (6)
    euler: PlantError
    continuous: PlantError
    heave_peak: float  # max |w| the plants saw [m/s]
    heave_bound: float  # w_bar [m/s]
    substeps: int

    @property
    def within_assumption1(self) -> bool:
        return self.heave_peak <= self.heave_bound

    @property
    def margin(self) -> float:
        return min(self.euler.margin, self.continuous.margin)


def _as_heave(heave: Any, n: int, dt: float, who: str) -> tuple[Callable[[float], float], np.ndarray]:
    """A heave callable w(t) and its samples w(i dt), from samples (held for dt) or a callable."""
    if callable(heave):
        fn = heave
        samples = np.array([float(fn(i * dt)) for i in range(n)])
    else:
        samples = np.asarray(heave, dtype=float).reshape(-1)
        if samples.size < n:
            raise SimulationError(
                f"{who}: heave needs at least {n} samples (one per input); got {samples.size}"
            )
        samples = samples[:n]
        vals = samples

        def fn(t: float) -> float:
            return float(vals[min(max(int(math.floor(t / dt + 1e-12)), 0), n - 1)])

    if not np.all(np.isfinite(samples)):
        raise SimulationError(f"{who}: heave samples must be finite; got {samples.tolist()}")
    return fn, samples


def _rollouts(
    design: Design,
    x0: np.ndarray,
    inputs: np.ndarray,
    w_fn: Callable[[float], float],
    w_samples: np.ndarray,
    substeps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nominal (Eq. 6), Euler plant (Eq. 4) and continuous plant (Eq. 2) from x0 under the same inputs."""
    from ..sim import rk4_step  # the closed loop's own integrator: the plant its runs see

    dt = design.mpc.dt
    n = inputs.shape[0]
    eul = _euler_fn()
    nom, ex, cx = [x0.copy()], [x0.copy()], [x0.copy()]
    h = dt / substeps
    xc = x0.copy()
    for i in range(n):
        u = inputs[i]
        nom.append(model.nominal_numpy(nom[-1], u, dt))
        xe = ex[-1]
        ex.append(np.array(eul(xe[0], xe[1], xe[2], u[0], u[1], float(w_samples[i]), dt), dtype=float))
        for j in range(substeps):
            xc = rk4_step(xc, u, w_fn, i * dt + j * h, h)
        cx.append(xc.copy())
    return np.array(nom), np.array(ex), np.array(cx)


def _plant_error(
    name: str, states: np.ndarray, nom: np.ndarray, reading: str, pos: Sequence[float], pit: Sequence[float]
) -> PlantError:
    e = states - nom
    ep = np.hypot(e[:, 0], e[:, 1])
    eth = np.abs(e[:, 2])
    en = np.linalg.norm(e, axis=1)
    res, tol = [], []
    for i in range(states.shape[0]):
        if reading == "literal":
            res.append(float(pos[i] - en[i]))
            tol.append(_tol(pos[i], en[i]))
        else:
            rp, rt = float(pos[i] - ep[i]), float(pit[i] - eth[i])
            res.append(min(rp, rt))
            tol.append(_tol(pos[i], ep[i]) if rp <= rt else _tol(pit[i], eth[i]))
    rows = tuple((float(s[0]), float(s[1]), float(s[2])) for s in states)
    return PlantError(
        name,
        rows,
        tuple(map(float, ep)),
        tuple(map(float, eth)),
        tuple(map(float, en)),
        tuple(res),
        tuple(tol),
    )


def _radii(design: Design, reading: str, n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Lemma 1 radii for i = 0..n (n may exceed the horizon: the closed form is extended)."""
    from ..theory import lemma1

    if reading not in READINGS:
        raise SimulationError(f"reading must be one of {', '.join(READINGS)}; got {reading!r}")
    if n <= design.mpc.horizon:
        r = lemma1.tightening_radii(design, reading)
        return tuple(r.position[: n + 1]), tuple(r.pitch[: n + 1])
    r = lemma1.tightening_radii(design.replace("mpc.horizon", n), reading)
    return tuple(r.position), tuple(r.pitch)


def _validate_state_inputs(x0: Any, inputs: Any, who: str) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x0, dtype=float).reshape(-1)
    u = np.asarray(inputs, dtype=float)
    if x.shape != (3,) or not np.all(np.isfinite(x)):
        raise SimulationError(f"{who}: x0 must be 3 finite numbers [x, z, theta]; got {x0!r}")
    if u.ndim != 2 or u.shape[1] != 2 or u.shape[0] < 1 or not np.all(np.isfinite(u)):
        raise SimulationError(
            f"{who}: inputs must be a finite (n, 2) array of [u, q] with n >= 1; got shape {u.shape}"
        )
    return x, u


def prediction_error_check(
    design: Design, x0: Any, inputs: Any, heave: Any, reading: str = "structural", substeps: int = 20
) -> PredictionErrorCheck:
    """Lemma 1 on one sequence: drive the Euler plant (4) and the continuous plant (2) (RK4,
    ``substeps`` per dt, zero-order-hold inputs, as the closed loop) from ``x0`` with ``inputs``
    ``(n, 2)`` and ``heave`` (n samples held for dt each, or a callable w(t)); compare each with
    the nominal prediction (6) from the same x0 and inputs against the radii of ``reading``.

    The inputs are not required to lie in U: outside U the radii do not apply (literal L_f uses
    u_bar), and the check reports what happens.
    """
    x, u = _validate_state_inputs(x0, inputs, "prediction_error_check")
    if not (isinstance(substeps, int) and substeps >= 1):
        raise SimulationError(f"prediction_error_check: substeps must be an integer >= 1; got {substeps!r}")
    n = u.shape[0]
    pos, pit = _radii(design, reading, n)
    w_fn, w = _as_heave(heave, n, design.mpc.dt, "prediction_error_check")
    nom, ex, cx = _rollouts(design, x, u, w_fn, w, substeps)
    peak = float(np.max(np.abs(w)))
    if callable(heave):  # the RK4 stages see w between samples too
        h = design.mpc.dt / substeps
        peak = max(peak, max(abs(float(w_fn(k * h / 2))) for k in range(2 * n * substeps + 1)))
    nominal = tuple((float(s[0]), float(s[1]), float(s[2])) for s in nom)
    return PredictionErrorCheck(
        reading,
        pos,
        pit,
        nominal,
        _plant_error("euler", ex, nom, reading, pos, pit),
        _plant_error("continuous", cx, nom, reading, pos, pit),
        peak,
        design.limits.heave_max,
        substeps,
    )


# =========================================================================== closed loop


def _as_disturbance(design: Design, disturbance: Any) -> Any:
    from ..sim import Disturbance, make_disturbance

    if disturbance is None:
        return make_disturbance(design)
    if isinstance(disturbance, Disturbance):
        return disturbance
    return sequence_disturbance(design, disturbance)


def run_closed_loop(
    design: Design,
    disturbance: Any = None,
    controller: Any = "rnmpc",
    t_max: float | None = None,
    world: Any = None,
    options: Any = None,
) -> tuple[Any, Any, Any]:
    """One closed-loop run: (trajectory, the Disturbance used, the SimOptions used)."""
    return _run(design, disturbance, controller, t_max, world, options)


def _run(
    design: Design, disturbance: Any, controller: Any, t_max: float | None, world: Any, options: Any
) -> tuple[Any, Any, Any]:
    from ..sim import SimOptions, make_controller, simulate

    dist = _as_disturbance(design, disturbance)
    ctrl = make_controller(design, controller) if isinstance(controller, str) else controller
    opt = options if options is not None else SimOptions()
    if t_max is not None:
        if not (t_max > 0):
            raise SimulationError(f"t_max must be > 0; got {t_max!r}")
        opt = SimOptions(**{**opt.__dict__, "t_max": float(t_max)})
    name = controller if isinstance(controller, str) else type(ctrl).__name__
    return simulate(design, ctrl, world=world, disturbance=dist, options=opt, name=name), dist, opt


@dataclass(frozen=True, eq=False)  # holds the trajectory (arrays)
class ClosedLoopCheck:
    """One closed-loop run against d_min (31) and U (14), residual per sample (> 0: room)."""

    t: tuple[float, ...]  # plant sample times [s]
    clearance_residual: tuple[float, ...]  # clearance - d_min at each plant sample [m]
    t_ctrl: tuple[float, ...]  # control sample times [s]
    input_residual: tuple[float, ...]  # min(u - u_min, u_bar - u, q_bar - |q|) per control step
    d_min: float
    heave_peak: float  # sup |w| of the disturbance [m/s]
    heave_bound: float  # w_bar
    end_reason: str
    statuses: tuple[str, ...]
    metrics: Any  # sim.Metrics
    trajectory: Any = field(repr=False)  # sim.Trajectory

    @property
    def margin_clearance(self) -> float:
        return float(min(self.clearance_residual))

    @property
    def margin_input(self) -> float:
        return float(min(self.input_residual)) if self.input_residual else math.inf

    @property
    def worst_clearance_time(self) -> float:
        return float(self.t[int(np.argmin(self.clearance_residual))])

    @property
    def within_assumption1(self) -> bool:
        return self.heave_peak <= self.heave_bound

    @property
    def holds(self) -> bool:
        """Clearance >= d_min at every sample and every applied input in U (within INPUT_TOL)."""
        from ..sim import INPUT_TOL

        return self.margin_clearance >= 0 and self.margin_input >= -INPUT_TOL


def _input_residual(design: Design, u: np.ndarray) -> np.ndarray:
    lim = design.limits
    if u.size == 0:
        return np.zeros(0)
    return np.minimum.reduce(
        [u[:, 0] - lim.surge_min, lim.surge_max - u[:, 0], lim.pitch_rate_max - np.abs(u[:, 1])]
    )


def closed_loop_check(
    design: Design,
    disturbance: Any = None,
    controller: Any = "rnmpc",
    t_max: float | None = None,
    world: Any = None,
    options: Any = None,
) -> ClosedLoopCheck:
    """Run ``controller`` (a name of ``sim.CONTROLLERS`` or a Controller) in closed loop
    under ``disturbance`` (a Disturbance, heave samples held for dt each, or None: ``[disturbance]``)
    on ``world`` (default ``[world]``) up to ``t_max`` (default: the mission's), and return the
    clearance and input residuals of :func:`~rnmpc_verify.sim.simulate` and its metrics."""
    from ..sim import compute_metrics

    tr, dist, _ = _run(design, disturbance, controller, t_max, world, options)
    d_min = design.mpc.safe_distance
    return ClosedLoopCheck(
        t=tuple(map(float, tr.t)),
        clearance_residual=tuple(map(float, tr.clearance - d_min)),
        t_ctrl=tuple(map(float, tr.t_ctrl)),
        input_residual=tuple(map(float, _input_residual(design, tr.inputs))),
        d_min=d_min,
        heave_peak=float(dist.peak()),
        heave_bound=design.limits.heave_max,
        end_reason=tr.end_reason,
        statuses=tuple(tr.status),
        metrics=compute_metrics(tr, design),
        trajectory=tr,
    )


@dataclass(frozen=True, eq=False)  # holds the trajectory (arrays)
class PlanContainmentCheck:
    """Realised states against the plans made i = 1..N steps earlier, residual[k][i-1] per plan k
    (radius_i minus the error, as in :class:`PlantError`; NaN where the run ended first or plan k
    is not a solver answer). Three realisations:

    * ``closed_loop``: the state the run reached at t_k + i dt (inputs re-planned every step:
      Lemma 1 does not claim this; it is what the tightening is used for);
    * ``replay_euler`` / ``replay_continuous``: plan k's own inputs applied from x_k under the
      run's heave, to the Euler plant (4) and the continuous plant (2), against the exact nominal
      rollout (6) of those inputs: Lemma 1's setting.
    """

    reading: str
    radius_position: tuple[float, ...]
    radius_pitch: tuple[float, ...]
    plan_steps: tuple[int, ...]  # control steps k whose plan was checked
    closed_loop: tuple[tuple[float, ...], ...]
    replay_euler: tuple[tuple[float, ...], ...]
    replay_continuous: tuple[tuple[float, ...], ...]
    heave_peak: float
    heave_bound: float
    end_reason: str
    trajectory: Any = field(repr=False)

    @staticmethod
    def _margin(rows: tuple[tuple[float, ...], ...]) -> float:
        a = np.array(rows, dtype=float)
        return float(np.nanmin(a)) if a.size and np.any(np.isfinite(a)) else math.inf

    @staticmethod
    def _worst(rows: tuple[tuple[float, ...], ...]) -> tuple[int, int] | None:
        a = np.array(rows, dtype=float)
        if not (a.size and np.any(np.isfinite(a))):
            return None
        r, c = np.unravel_index(int(np.nanargmin(a)), a.shape)
        return int(r), int(c) + 1

    @property
    def margin_closed_loop(self) -> float:
        return self._margin(self.closed_loop)

    @property
    def margin_replay_euler(self) -> float:
        return self._margin(self.replay_euler)

    @property
    def margin_replay_continuous(self) -> float:
        return self._margin(self.replay_continuous)

    def worst(self, which: str = "closed_loop") -> tuple[int, int] | None:
        """(control step k, prediction step i) of the smallest residual of ``which``."""
        row = self._worst(getattr(self, which))
        return None if row is None else (self.plan_steps[row[0]], row[1])


def plan_containment_check(
    design: Design,
    disturbance: Any = None,
    controller: Any = "rnmpc",
    t_max: float | None = 30.0,
    reading: str = "structural",
    world: Any = None,
    options: Any = None,
    trajectory: Any = None,
) -> PlanContainmentCheck:
    """Run a short closed loop (or take ``trajectory`` with its ``disturbance``) and compare each
    realised state with the plan made i steps earlier against the Lemma 1 radius of ``reading``
    (see :class:`PlanContainmentCheck`)."""
    if trajectory is None:
        tr, dist, opt = _run(design, disturbance, controller, t_max, world, options)
        substeps = opt.substeps
    else:
        tr, dist = trajectory, _as_disturbance(design, disturbance)
        substeps = int(tr.info.get("substeps", 20))
    N, dt = design.mpc.horizon, design.mpc.dt
    pos, pit = _radii(design, reading, N)
    K = tr.t_ctrl.size
    steps, cl_rows, re_rows, rc_rows = [], [], [], []

    def resid(err: np.ndarray, i: int) -> float:
        ep, eth, en = float(np.hypot(err[0], err[1])), abs(float(err[2])), float(np.linalg.norm(err))
        return pos[i] - en if reading == "literal" else min(pos[i] - ep, pit[i] - eth)

    for k in range(K):
        plan, pu = tr.plans[k], tr.plan_inputs[k]
        if (
            tr.status[k] != "ok"
            or plan.shape[0] < N + 1
            or not np.all(np.isfinite(plan[: N + 1]))
            or not np.all(np.isfinite(pu[:N]))
        ):
            continue
        steps.append(k)
        tk = float(tr.t_ctrl[k])
        cl = [resid(tr.states_ctrl[k + i] - plan[i], i) if k + i < K else math.nan for i in range(1, N + 1)]
        w_fn = lambda t, tk=tk: float(dist(tk + t))  # noqa: E731 - the run's heave from t_k
        samples = np.array([w_fn(i * dt) for i in range(N)])
        nom, ex, cx = _rollouts(
            design, tr.states_ctrl[k].copy(), np.asarray(pu[:N], float), w_fn, samples, substeps
        )
        cl_rows.append(tuple(cl))
        # replays against the exact nominal rollout of the plan's inputs (Lemma 1 compares with
        # Eq. 6, and the solver's plan satisfies (9c) only to its tolerance)
        re_rows.append(tuple(resid(ex[i] - nom[i], i) for i in range(1, N + 1)))
        rc_rows.append(tuple(resid(cx[i] - nom[i], i) for i in range(1, N + 1)))
    return PlanContainmentCheck(
        reading,
        pos,
        pit,
        tuple(steps),
        tuple(cl_rows),
        tuple(re_rows),
        tuple(rc_rows),
        float(dist.peak()),
        design.limits.heave_max,
        tr.end_reason,
        tr,
    )
