"""The run monitor: on one closed-loop run, the slack of every certified bound of the
path-following formulation and of every premise its statements still name.

Let leg l run to waypoint l with pitch theta_l, (e, s, psi) the cross-track, along-track and
pitch error of a state in leg l's frame (``control.pathfollow.Legs.errors``), the leg followed
at control sample k the controller's switching rule replayed on the logged states
(:func:`legs_followed`), e_bar the corridor (``pathfollow.conditions.corridor``), r_i the
tightening of the controller's reading (``pathfollow.conditions.tightening``; gamma = r_1, the
per-step radius), P_T the terminal set's matrix, f the nominal (Euler) map of Eq. (5), h the
plant step, dt the control step. A slack is positive with room, negative where the run broke
the bound; each is the minimum over the run.

=================  ==================================================  ==============  ======
slack              bound or premise                                     sampled at      unit
=================  ==================================================  ==============  ======
``cross_track``    e_bar - |e_k|, k >= 1 (``pathfollow.iss``)           control         m
``switch``         1 - xi_l^T P_T xi_l at every leg switch l -> l+1     switches        1
                   whose claim rests on x_k in T_l (``pathfollow.leg_switch``),
                   xi_l = (e, psi) of x_k in leg l's frame; where the
                   controller reports the route (``(WHY, x'P_T x = LEVEL)``),
                   a switch onto a checked plan names no such premise
``progress``       s(t_j+1) - s(t_j) - v_floor h, both in the frame of  plant           m
                   the leg followed at t_j: s never falls back
                   (v_floor the certified speed floor of
                   ``pathfollow.progress`` where registered, else 0)
``terrain_reach``  the along-track range ``pathfollow.terrain_clearance`` control         m
                   assumes: min(s_k + L_l + back_l, s_sw(l) + W - s_k)
                   (``pathfollow.terrain.reach``)
``arrival``        T_l - t_l: leg l left (its switch; the last leg:      legs            s
                   abeam its waypoint, s >= 0) no later than its
                   certified time T_l (``pathfollow.progress``'s
                   values ``arrival_times_s``; skipped where there are none);
                   a leg not left counts T_l - t_end
``tube``           gamma - |e(x_k+1) - e(f(x_k, u_k))|: the measured    control         m
                   one-step prediction error of e against the
                   tightening's per-step radius (what r_i = i gamma rests on)
``cruise_pitch``   psi_c - |psi(t)| in the frame of the leg followed    plant           deg
                   at t: ``pathfollow.sensing``'s first premise
                   (:func:`..pathfollow.sensing.cruise_pitch_bound`);
                   only with ``[world.unknown]`` (without it the
                   sensing claim is vacuous and rests on nothing)
=================  ==================================================  ==============  ======

The bounds are read from the design (:func:`certified_bounds`, once per design and reading), not
decided: whether a condition holds is ``check``'s answer; the monitor says whether this run kept
what the statements claim. A slack that is negative is an event of kind ``negative_slack`` (one
per slack: its first time, the worst value and how many samples). The monitor speaks of the
path-following RNMPC on a path-following design; any other run is not monitored (``applies``
False, with the reason).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .trajectory import Event

if TYPE_CHECKING:
    from ..design import Design
    from .trajectory import Trajectory

__all__ = [
    "SLACKS",
    "Slack",
    "CertifiedBounds",
    "MonitorResult",
    "certified_bounds",
    "legs_followed",
    "monitor",
    "not_monitored",
    "EVENT_KIND",
]

#: the monitored slacks: name -> (unit, what it bounds)
SLACKS: dict[str, tuple[str, str]] = {
    "cross_track": ("m", "e_bar - |e_k| (k >= 1), pathfollow.iss"),
    "switch": ("1", "1 - xi' P_T xi at each leg switch (state in T_l), pathfollow.leg_switch"),
    "progress": ("m", "s(t_j+1) - s(t_j) - v_floor h: no falling back along the leg"),
    "terrain_reach": ("m", "the along-track range of pathfollow.terrain_clearance's reach"),
    "arrival": ("s", "certified time a leg is left by - the time it is left, pathfollow.progress"),
    "tube": ("m", "gamma - |one-step prediction error of e|, the tightening's per-step radius"),
    "cruise_pitch": ("deg", "psi_c - |psi|, the cruise pitch error pathfollow.sensing assumes"),
}
#: the event of a negative slack
EVENT_KIND = "negative_slack"
#: the condition whose values give the certified speed floor and arrival times (where registered)
PROGRESS_ID = "pathfollow.progress"


@dataclass(frozen=True)
class Slack:
    """One monitored slack over a run: ``value`` the minimum (nan: not measured, ``why``)."""

    name: str
    unit: str
    value: float
    t: float  # [s] when the minimum was taken (nan: not measured)
    samples: int  # how many samples were measured
    negative: int  # how many of them were < 0
    first_negative_t: float = math.nan  # [s]
    why: str = ""  # why it was not measured, or what it compared

    @property
    def broken(self) -> bool:
        return self.negative > 0

    def to_json(self) -> dict[str, Any]:
        def clean(v: Any) -> Any:
            return None if isinstance(v, float) and not math.isfinite(v) else v

        return {k: clean(v) for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class CertifiedBounds:
    """What the path-following statements claim for a design, as the monitor reads them."""

    reading: str
    corridor: float  # e_bar [m]
    gamma: float  # r_1 [m]
    terminal_set: tuple[tuple[float, float], tuple[float, float]]  # P_T
    switch_points: tuple[float | None, ...]  # the controller's s_sw per pair
    reach: tuple[tuple[float, float], ...]  # terrain.reach (back, forward) per leg [m]
    leg_lengths: tuple[float, ...]  # [m]
    window_ahead: tuple[float, ...]  # s_sw(l) + W per leg [m] (terrain's forward premise)
    speed_floor: float | None  # [m/s], pathfollow.progress (None: none certified)
    arrival_times: tuple[float, ...] | None  # [s] per waypoint, pathfollow.progress
    sources: dict[str, str] = field(default_factory=dict)
    cruise_pitch: float | None = None  # psi_c [rad], pathfollow.sensing (None: no [world.unknown])

    def to_json(self) -> dict[str, Any]:
        return {
            "reading": self.reading,
            "corridor_m": self.corridor,
            "gamma_m": self.gamma,
            "terminal_set": [list(r) for r in self.terminal_set],
            "switch_points_m": list(self.switch_points),
            "speed_floor_m_s": self.speed_floor,
            "arrival_times_s": None if self.arrival_times is None else list(self.arrival_times),
            "cruise_pitch_deg": None if self.cruise_pitch is None else math.degrees(self.cruise_pitch),
            "sources": dict(self.sources),
        }


@dataclass(frozen=True)
class MonitorResult:
    """The slacks of one run (``applies`` False: not monitored, ``reason`` says why)."""

    applies: bool
    reason: str
    slacks: tuple[Slack, ...]
    bounds: CertifiedBounds | None
    max_cross_track_ratio: float = math.nan  # max_k>=1 |e_k| / e_bar
    switches: int = 0

    def slack(self, name: str) -> Slack:
        return next(s for s in self.slacks if s.name == name)

    @property
    def negative(self) -> tuple[Slack, ...]:
        return tuple(s for s in self.slacks if s.broken)

    def events(self) -> tuple[Event, ...]:
        """One ``negative_slack`` event per broken slack, at its first negative sample."""
        return tuple(
            Event(
                float(s.first_negative_t),
                EVENT_KIND,
                f"{s.name}: slack {s.value:.6g} {s.unit} at t = {s.t:.2f} s "
                f"({s.negative} of {s.samples} samples < 0; {SLACKS[s.name][1]})",
            )
            for s in self.negative
        )

    def to_json(self) -> dict[str, Any]:
        def clean(v: float) -> float | None:
            return v if math.isfinite(v) else None

        return {
            "applies": self.applies,
            "reason": self.reason,
            "slacks": [s.to_json() for s in self.slacks],
            "negative": [s.name for s in self.negative],
            "max_cross_track_ratio": clean(self.max_cross_track_ratio),
            "switches": self.switches,
            "bounds": None if self.bounds is None else self.bounds.to_json(),
        }


def not_monitored(reason: str) -> MonitorResult:
    """The result of a run the monitor does not speak of."""
    return MonitorResult(False, reason, (), None)


_BOUNDS: dict[tuple[str, str], CertifiedBounds | str] = {}


def _progress_values(design: Design, reading: str) -> tuple[dict[str, Any] | None, str]:
    """The values of ``pathfollow.progress`` where it is registered (decided once), and its
    verdict or why there are none."""
    from ..theory import registry
    from ..theory.condition import ReadingContext

    try:
        cond = registry.get(PROGRESS_ID)
    except KeyError:
        return None, f"{PROGRESS_ID} is not registered: no certified speed floor or arrival time"
    try:
        if cond.forall:
            from ..certify.aggregate import decide_alone

            res = decide_alone(design, PROGRESS_ID, reading)
        else:
            res = ReadingContext(design, reading).result(cond)
    except Exception as exc:  # noqa: BLE001 - a condition that cannot be evaluated gives no bound
        return None, f"{PROGRESS_ID} could not be evaluated ({type(exc).__name__}: {exc})"
    return dict(res.values), f"{PROGRESS_ID} ({reading}): {res.verdict}"


def certified_bounds(design: Design, reading: str = "structural") -> CertifiedBounds | str:
    """The bounds the path-following statements claim for ``design`` (cached per design and
    reading), or why there are none (a string)."""
    key = (repr(design.raw_toml), reading)
    if key in _BOUNDS:
        return _BOUNDS[key]
    res = _bounds(design, reading)
    if len(_BOUNDS) > 64:
        _BOUNDS.clear()
    _BOUNDS[key] = res
    return res


def _bounds(design: Design, reading: str) -> CertifiedBounds | str:
    from ..control.pathfollow import path_setup
    from ..pathfollow.conditions import tightening
    from ..pathfollow.terrain import leg_points, reach

    if not design.formulation.path_following:
        return "the paper formulation: no path-following bound to monitor"
    setup = path_setup(design, reading)
    if setup.ingredients is None or setup.reason is not None:
        return f"no certified bound to monitor: {setup.reason}"
    r = tightening(design, reading)  # read here, so a change of the tightening is picked up
    th = design.mission.reference_pitches()
    sw = setup.switch_points
    # terrain's reach takes a collinear pair's switch at s >= 0 (its _switch plans no point there)
    sw_terrain = tuple(None if th[j + 1] == th[j] else s for j, s in enumerate(sw))
    e_bar = float(setup.corridor)
    rch = tuple(reach(design, e_bar, sw_terrain))
    pts = leg_points(design)
    lengths = tuple(math.dist(a, b) for a, b in zip(pts, pts[1:], strict=False))
    lim = design.limits
    ahead = tuple(b - design.mpc.horizon * lim.surge_max * design.mpc.dt for _, b in rch)
    values, source = _progress_values(design, reading)
    floor, arrive = None, None
    if values is not None:
        v = values.get("speed_floor")
        floor = float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None
        a = values.get("arrival_times_s")
        if isinstance(a, (list, tuple)) and len(a) == len(design.mission.waypoints):
            arrive = tuple(float(x) for x in a)
    ti = setup.ingredients
    psi_c = None
    if design.world.unknown is not None:
        from ..pathfollow.sensing import cruise_pitch_bound

        bound = cruise_pitch_bound(design)
        psi_c = None if bound is None else float(bound)
    return CertifiedBounds(
        reading=reading,
        corridor=e_bar,
        gamma=float(r[1]),
        terminal_set=ti.terminal_set,
        switch_points=sw,
        reach=rch,
        leg_lengths=lengths,
        window_ahead=ahead,
        speed_floor=floor,
        arrival_times=arrive,
        sources={
            "corridor": "pathfollow.conditions.corridor (pathfollow.iss: |e_k| <= e_bar)",
            "gamma": f"pathfollow.conditions.tightening({reading!r})[1]",
            "terminal_set": "the terminal ingredients (pathfollow.synthesis)",
            "switch_points": "control.pathfollow.path_setup (legswitch.plan_switch)",
            "reach": "pathfollow.terrain.reach",
            "progress": source,
            "cruise_pitch": "pathfollow.sensing.cruise_pitch_bound (premise 1)"
            if psi_c is not None
            else "no [world.unknown]: nothing uncharted, no sensing premise",
        },
        cruise_pitch=psi_c,
    )


_SWITCH = re.compile(r"^leg_switch: (\d+) -> (\d+)")
_LEVEL = re.compile(r"x'P_T x = ([-+0-9.eE]+|inf|nan)")
#: the switch routes whose claim covers the state because it is in T_l (the premise the slack
#: measures); a switch onto a checked plan of the next leg, or with no claim, names no such premise
_FROM_T = ("from T_l", "past the window")


def legs_followed(design: Design, traj: Trajectory, reading: str = "structural") -> np.ndarray:
    """The leg followed at each control sample: the loop's active leg for the paper formulation;
    for the path-following one the leg the controller reported by its ``leg_switch`` events
    (:func:`rnmpc_verify.control.pathfollow.legs_followed`; ``reading`` is kept for the callers)."""
    if design.formulation.path_following:
        from ..control.pathfollow import legs_followed as reported

        return reported(design, traj)
    idx = np.minimum(np.searchsorted(traj.t, traj.t_ctrl, side="left"), len(traj.t) - 1)
    return np.asarray(traj.waypoint)[idx].astype(int)


def _switch_slacks(
    traj: Trajectory, followed: np.ndarray, legs: Any, pt: np.ndarray
) -> tuple[list[float], list[float], int]:
    """(slacks, times, switches): 1 - xi_l' P_T xi_l at every switch whose claim rests on the
    state being in T_l. A controller that reports the route and level (``(WHY, x'P_T x = LEVEL)``)
    is read as it says; one that does not has every switch measured from the logged state."""
    said = {float(e.t): e.detail for e in traj.events if e.kind == "controller" and _SWITCH.match(e.detail)}
    xs, tc = np.asarray(traj.states_ctrl, float), np.asarray(traj.t_ctrl, float)
    vals, times, n = [], [], 0
    for k in range(1, len(followed)):
        if followed[k] == followed[k - 1]:
            continue
        n += 1
        detail = said.get(float(tc[k]), "")
        level = _LEVEL.search(detail)
        if level is not None:
            if not any(r in detail for r in _FROM_T):
                continue  # proved another way, or no claim: no T_l premise here
            vals.append(1.0 - float(level.group(1)))
        else:
            ee, _, psi = legs.errors(xs[k], int(followed[k - 1]))
            xi = np.array([ee, psi])
            vals.append(1.0 - float(xi @ pt @ xi))
        times.append(float(tc[k]))
    return vals, times, n


def _slack(name: str, values: np.ndarray, times: np.ndarray, why: str = "") -> Slack:
    unit = SLACKS[name][0]
    ok = np.isfinite(values)
    values, times = values[ok], times[ok]
    if values.size == 0:
        return Slack(name, unit, math.nan, math.nan, 0, 0, math.nan, why or "no sample to measure")
    i = int(np.argmin(values))
    neg = values < 0
    first = float(times[int(np.argmax(neg))]) if neg.any() else math.nan
    return Slack(name, unit, float(values[i]), float(times[i]), int(values.size), int(neg.sum()), first, why)


def monitor(design: Design, traj: Trajectory, reading: str = "structural") -> MonitorResult:
    """The slacks of ``traj``, a run of the path-following RNMPC on ``design`` (module doc)."""
    from ..control.pathfollow import Legs
    from ..model import nominal_numpy

    b = certified_bounds(design, reading)
    if isinstance(b, str):
        return not_monitored(b)
    legs = Legs.of(design)
    followed = legs_followed(design, traj, reading)
    xs_c, tc = np.asarray(traj.states_ctrl, float), np.asarray(traj.t_ctrl, float)
    n = len(followed)
    if n == 0:
        return not_monitored("the run has no control sample")
    err = np.array([legs.errors(x, int(lg)) for x, lg in zip(xs_c, followed, strict=True)]).reshape(-1, 3)
    e, s = err[:, 0], err[:, 1]

    # |e_k| <= e_bar, k >= 1
    cross = _slack("cross_track", b.corridor - np.abs(e[1:]), tc[1:], f"e_bar = {b.corridor:g} m")
    ratio = float(np.max(np.abs(e[1:])) / b.corridor) if n > 1 else math.nan

    # state in T_l at each switch l -> l' whose claim rests on it (the frame of the leg left)
    sw_vals, sw_t, n_sw = _switch_slacks(traj, followed, legs, np.array(b.terminal_set, float))
    switch = _slack(
        "switch",
        np.array(sw_vals),
        np.array(sw_t),
        "" if sw_vals else "no leg switch in the run" if not n_sw else "no switch rests on T_l membership",
    )

    # s never falls back (less the certified floor), plant samples, the frame of the leg at t_j
    tp, xp = np.asarray(traj.t, float), np.asarray(traj.states, float)
    kk = np.clip(np.searchsorted(tc, tp, side="right") - 1, 0, n - 1)
    lp = followed[kk]
    tang = np.stack([np.cos(legs.pitches[lp]), -np.sin(legs.pitches[lp])], axis=1)
    ds = np.einsum("ij,ij->i", tang[:-1], xp[1:, :2] - xp[:-1, :2])
    v_floor = b.speed_floor if b.speed_floor is not None else 0.0
    prog = _slack(
        "progress",
        ds - v_floor * np.diff(tp),
        tp[1:],
        f"v_floor = {v_floor:g} m/s"
        + ("" if b.speed_floor is not None else " (none certified: no fall-back)"),
    )

    # terrain's along-track premise
    lg = followed.astype(int)
    back = np.array([b.reach[j][0] for j in lg])
    length = np.array([b.leg_lengths[j] for j in lg])
    ahead = np.array([b.window_ahead[j] for j in lg])
    terrain = _slack(
        "terrain_reach", np.minimum(s + length + back, ahead - s), tc, "pathfollow.terrain.reach"
    )

    # certified arrival times
    if b.arrival_times is None:
        arrival = Slack("arrival", "s", math.nan, math.nan, 0, 0, math.nan, b.sources["progress"])
    else:
        # what pathfollow.progress certifies: the time by which leg l is left (its switch; the last
        # leg: abeam its waypoint, s >= 0), not the loop's R_d disc, which a corridor wider than
        # R_d need not meet
        t_end = float(tp[-1])
        cert = np.array(b.arrival_times)
        left = np.full(cert.size, np.nan)
        for j in range(cert.size):
            hit = (
                np.nonzero(followed > j)[0]
                if j < cert.size - 1
                else np.nonzero((followed == j) & (s >= 0))[0]
            )
            if hit.size:
                left[j] = tc[hit[0]]
        got = np.where(np.isfinite(left), left, t_end)
        arrival = _slack(
            "arrival",
            cert - got,
            got,
            "T_l - t_l, t_l the sample leg l is left (the last: abeam its waypoint); a leg not left "
            "counts T_l - t_end",
        )

    # the sampled-data tube: one-step prediction error of e against gamma = r_1
    if n > 1:
        pred = nominal_numpy(xs_c[:-1], np.asarray(traj.inputs, float)[: n - 1], design.mpc.dt)
        nrm = np.stack([np.sin(legs.pitches[lg[:-1]]), np.cos(legs.pitches[lg[:-1]])], axis=1)
        de = np.einsum("ij,ij->i", nrm, xs_c[1:, :2] - pred[:, :2])
        tube = _slack("tube", b.gamma - np.abs(de), tc[1:], f"gamma = r_1 = {b.gamma:g} m")
    else:
        tube = _slack("tube", np.zeros(0), np.zeros(0), "one control sample: no step to measure")

    # the sensing premise: |psi| <= psi_c at every plant sample, in the frame of the leg followed
    if b.cruise_pitch is None:
        pitch = Slack("cruise_pitch", "deg", math.nan, math.nan, 0, 0, math.nan, b.sources["cruise_pitch"])
    else:
        psi = xp[:, 2] - legs.pitches[lp]
        pitch = _slack(
            "cruise_pitch",
            np.degrees(b.cruise_pitch - np.abs(psi)),
            tp,
            f"psi_c = {math.degrees(b.cruise_pitch):.6g} deg",
        )

    slacks = (cross, switch, prog, terrain, arrival, tube, pitch)
    return MonitorResult(True, "monitored", slacks, b, ratio, n_sw)
