"""Heave disturbance w(t) with |w| <= w_bar (Assumption 1).

Let w_bar denote ``limits.heave_max`` and A the profile's ``amplitude`` (A <= w_bar unless the
user asks otherwise; the bound is recorded, not enforced, so that Assumption 1 can be broken
on purpose and the run shows what happens).

====================  =====================================================  ====================
kind                   profile                                                parameters
====================  =====================================================  ====================
``heave_dynamics``     first-order heave dynamics tau w' = -w + A delta/d_max  seed, A, (tau, d_max)
                       driven by random rudder angles |delta| <= d_max held
                       for random times: the paper's Fig. 3 way [recon]
``constant``           w = A                                                  A
``sinusoid``           w = A sin(2 pi t / T + phi)                            A, T = period, phi
``bang_bang``          w = A sign(sin(2 pi t / T)) (worst case: always at     A, T
                       the bound, switching)
``sequence``           user samples, each held for dt; the last is held on    values, dt
====================  =====================================================  ====================

:class:`StateFeedbackHeave` is the adversary that needs the state: at each control sample t_k it
picks w_k from the sampled state and input (``against_pitch_rate``: w_k = -A sign(q_k);
``along_cross_track``: w_k = A sign(e_k), e_k the cross-track error to the leg the controller
follows), held over [t_k, t_k + dt). Causal and deterministic: the closed loop decides w_k after
the controller's output and before integrating the interval; sign(0) = +1, so |w_k| = A always.
The run's realised profile is the ``sequence`` of the w_k (:meth:`StateFeedbackHeave.realised`).

Jumps. ``bang_bang`` and ``sequence`` are piecewise constant: :meth:`Disturbance.jumps` lists their
switch times, and the plant integrates each constant piece on its own (:mod:`.plant`), so a switch
inside a plant step is integrated as the vehicle sees it, not smeared by RK4's stage evaluations.

The paper obtains w(t) from the vehicle's dynamic model at 20 m/s with random rudder angles
within the rudder's limit (Fig. 3, no data). The reconstruction here is the simplest such
model: heave responds to the rudder with time constant ``HEAVE_TIME_CONSTANT`` and gain
A / ``RUDDER_MAX``, so a rudder held at its limit drives |w| to A and never beyond (the
response of a first-order lag to a bounded input stays within the input's bound). Between
rudder changes the response is integrated in closed form, so w(t) is exact at any t.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..errors import SimulationError

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "Disturbance",
    "StateFeedbackHeave",
    "FEEDBACK_LAWS",
    "make_disturbance",
    "HEAVE_TIME_CONSTANT",
    "RUDDER_MAX",
    "RUDDER_HOLD",
]

#: heave response time constant of the reconstructed Fig. 3 dynamics [s]
HEAVE_TIME_CONSTANT = 3.0
#: horizontal-rudder limit [rad] (25 deg, a typical stern-plane limit)
RUDDER_MAX = math.radians(25.0)
#: range of random rudder hold times [s]
RUDDER_HOLD = (2.0, 12.0)
#: how far ahead the heave-dynamics rudder schedule is drawn [s]
_SCHEDULE_HORIZON = 4000.0


@dataclass(frozen=True)
class Disturbance:
    """A heave-velocity profile; call it with a time or an array of times."""

    kind: str
    amplitude: float
    period: float = 30.0
    dt: float = 1.0
    values: tuple[float, ...] = ()
    seed: int = 0
    bound: float | None = None  # w_bar of Assumption 1, for the record
    phase: float = 0.0  # sinusoid: phi [rad]
    # heave_dynamics schedule: switch times t_k, rudder angles, and w at each t_k
    _knots_t: tuple[float, ...] = ()
    _knots_delta: tuple[float, ...] = ()
    _knots_w: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("heave_dynamics", "constant", "sinusoid", "bang_bang", "sequence"):
            raise SimulationError(
                f"unknown disturbance kind {self.kind!r}; kinds are heave_dynamics, "
                "constant, sinusoid, bang_bang, sequence"
            )
        if not (self.amplitude >= 0 and math.isfinite(self.amplitude)):
            raise SimulationError(f"disturbance amplitude must be finite and >= 0; got {self.amplitude}")
        if not math.isfinite(self.phase):
            raise SimulationError(f"disturbance phase must be finite; got {self.phase}")
        if not (self.period > 0 and self.dt > 0):
            raise SimulationError(f"disturbance period and dt must be > 0; got {self.period}, {self.dt}")
        if self.kind == "sequence" and not self.values:
            raise SimulationError("a 'sequence' disturbance needs at least one value")
        if self.kind == "heave_dynamics" and not self._knots_t:
            rng = np.random.default_rng(self.seed)
            ts, ds, ws = [0.0], [], [0.0]
            while ts[-1] < _SCHEDULE_HORIZON:
                ds.append(float(rng.uniform(-RUDDER_MAX, RUDDER_MAX)))
                hold = float(rng.uniform(*RUDDER_HOLD))
                w_inf = self.amplitude * ds[-1] / RUDDER_MAX
                ws.append(w_inf + (ws[-1] - w_inf) * math.exp(-hold / HEAVE_TIME_CONSTANT))
                ts.append(ts[-1] + hold)
            object.__setattr__(self, "_knots_t", tuple(ts))
            object.__setattr__(self, "_knots_delta", tuple(ds))
            object.__setattr__(self, "_knots_w", tuple(ws))

    # array views for the evaluations (not fields: equality and repr use the tuples)
    @cached_property
    def _kt(self) -> np.ndarray:
        return np.asarray(self._knots_t, float)

    @cached_property
    def _kd(self) -> np.ndarray:
        return np.asarray(self._knots_delta, float)

    @cached_property
    def _kw(self) -> np.ndarray:
        return np.asarray(self._knots_w, float)

    @cached_property
    def _vals(self) -> np.ndarray:
        return np.asarray(self.values, float)

    def __call__(self, t: float | np.ndarray) -> float | np.ndarray:
        if isinstance(t, (float, int)):
            return self._scalar(float(t))
        tt = np.asarray(t, dtype=float)
        a = self.amplitude
        if self.kind == "constant":
            w = np.full_like(tt, a)
        elif self.kind == "sinusoid":
            w = a * np.sin(2 * np.pi * tt / self.period + self.phase)
        elif self.kind == "bang_bang":
            ph = np.mod(tt, self.period)
            w = np.where(ph < 0.5 * self.period, a, -a)
        elif self.kind == "sequence":
            v = self._vals
            k = np.clip(np.floor(tt / self.dt + 1e-12).astype(np.int64), 0, v.size - 1)
            w = v[k]
        else:
            kt = self._kt
            if np.any(tt > kt[-1]):
                raise SimulationError(
                    f"heave_dynamics disturbance is defined up to t = {kt[-1]:.0f} s; "
                    f"asked for t = {float(np.max(tt)):.1f} s"
                )
            k = np.clip(np.searchsorted(kt, tt, side="right") - 1, 0, len(self._knots_delta) - 1)
            w_inf = a * self._kd[k] / RUDDER_MAX
            w0 = self._kw[k]
            w = w_inf + (w0 - w_inf) * np.exp(-(tt - kt[k]) / HEAVE_TIME_CONSTANT)
        return float(w) if np.ndim(t) == 0 else w

    def _scalar(self, t: float) -> float:
        """The same profile at one time, without array overhead (the plant calls this)."""
        a = self.amplitude
        if self.kind == "constant":
            return a
        if self.kind == "sinusoid":
            return a * math.sin(2 * math.pi * t / self.period + self.phase)
        if self.kind == "bang_bang":
            return a if (t % self.period) < 0.5 * self.period else -a
        if self.kind == "sequence":
            k = min(max(int(math.floor(t / self.dt + 1e-12)), 0), len(self.values) - 1)
            return float(self.values[k])
        kt = self._knots_t
        if t > kt[-1]:
            raise SimulationError(
                f"heave_dynamics disturbance is defined up to t = {kt[-1]:.0f} s; asked for t = {t:.1f} s"
            )
        k = min(max(bisect.bisect_right(kt, t) - 1, 0), len(self._knots_delta) - 1)
        w_inf = a * self._knots_delta[k] / RUDDER_MAX
        return w_inf + (self._knots_w[k] - w_inf) * math.exp(-(t - kt[k]) / HEAVE_TIME_CONSTANT)

    def defined_until(self) -> float:
        """The last time w(t) is defined at (the heave-dynamics schedule's end; inf otherwise)."""
        return self._knots_t[-1] if self.kind == "heave_dynamics" else math.inf

    @property
    def piecewise_constant(self) -> bool:
        """Whether w(t) is constant between the times of :meth:`jumps` (the plant then holds it
        over each piece)."""
        return self.kind in ("bang_bang", "sequence")

    def jumps(self, t0: float, t1: float) -> tuple[float, ...]:
        """The switch times of a piecewise-constant profile strictly inside (t0, t1), in order
        (none for the continuous kinds)."""
        if self.kind == "bang_bang":
            half = 0.5 * self.period
            m = max(1, math.floor(t0 / half) + 1)
            out = []
            while m * half < t1:
                if m * half > t0:
                    out.append(m * half)
                m += 1
            return tuple(out)
        if self.kind == "sequence":
            lo = max(1, math.floor(t0 / self.dt) + 1)
            hi = len(self.values) - 1
            seq = []
            for k in range(lo, hi + 1):
                b = k * self.dt
                if b >= t1:
                    break  # k dt only grows with k (rounding is monotone): none later is inside
                if t0 < b:
                    seq.append(b)
            return tuple(seq)
        return ()

    def rudder(self, t: float | np.ndarray) -> np.ndarray:
        """The random rudder angle driving a ``heave_dynamics`` profile (zeros otherwise)."""
        tt = np.asarray(t, dtype=float)
        if self.kind != "heave_dynamics":
            return np.zeros_like(tt)
        kt = np.asarray(self._knots_t)
        k = np.clip(np.searchsorted(kt, tt, side="right") - 1, 0, len(self._knots_delta) - 1)
        return np.asarray(self._knots_delta)[k]

    def peak(self) -> float:
        """sup |w(t)| over all t (exact for every kind)."""
        if self.kind == "sequence":
            return float(np.max(np.abs(self.values)))
        if self.kind == "heave_dynamics":
            return max(
                max(abs(w) for w in self._knots_w),
                self.amplitude * max(abs(d) for d in self._knots_delta) / RUDDER_MAX,
            )
        return self.amplitude

    def describe(self) -> dict:
        out = {
            "kind": self.kind,
            "amplitude": self.amplitude,
            "period": self.period,
            "dt": self.dt,
            "seed": self.seed,
            "values": list(self.values),
            "bound": self.bound,
            "peak": self.peak(),
        }
        if self.phase:  # only where set: the documents of every earlier profile are unchanged
            out["phase"] = self.phase
        return out


#: the state-feedback laws of :class:`StateFeedbackHeave`
FEEDBACK_LAWS = {
    "against_pitch_rate": "w_k = -A sign(q_k): heave against the commanded pitch rate",
    "along_cross_track": "w_k = A sign(e_k): heave pushing the cross-track error outwards",
}


@dataclass(frozen=True)
class StateFeedbackHeave:
    """The adversary that reads the sampled state (module doc): w_k = law(x_k, u_k, e_k), held
    over the control interval; |w_k| = ``amplitude`` at every instant."""

    law: str
    amplitude: float
    dt: float = 1.0
    bound: float | None = None  # w_bar of Assumption 1, for the record

    def __post_init__(self) -> None:
        if self.law not in FEEDBACK_LAWS:
            raise SimulationError(
                f"unknown state-feedback heave law {self.law!r}; laws are {', '.join(FEEDBACK_LAWS)}"
            )
        if not (self.amplitude >= 0 and math.isfinite(self.amplitude)):
            raise SimulationError(f"disturbance amplitude must be finite and >= 0; got {self.amplitude}")
        if not (self.dt > 0 and math.isfinite(self.dt)):
            raise SimulationError(f"state-feedback heave dt must be > 0; got {self.dt}")

    kind: ClassVar[str] = "state_feedback"

    def value(self, u: np.ndarray, cross_track: float) -> float:
        """w_k from the applied input u_k = (u, q) and the cross-track error e_k [m/s]."""
        a = self.amplitude
        if self.law == "against_pitch_rate":
            return -a if float(u[1]) >= 0 else a
        return a if cross_track >= 0 else -a

    def realised(self, values: tuple[float, ...] | list[float]) -> Disturbance:
        """The profile a run met: its w_k as a ``sequence`` (each held for dt)."""
        vals = tuple(float(v) for v in values) or (0.0,)
        return Disturbance("sequence", self.amplitude, dt=self.dt, values=vals, bound=self.bound)

    def peak(self) -> float:
        return self.amplitude

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "law": self.law,
            "meaning": FEEDBACK_LAWS[self.law],
            "amplitude": self.amplitude,
            "dt": self.dt,
            "bound": self.bound,
            "peak": self.peak(),
        }


def make_disturbance(design: Design, kind: str | None = None, amplitude: float | None = None) -> Disturbance:
    """The disturbance of ``[disturbance]``, optionally with another kind or amplitude."""
    spec = design.disturbance
    return Disturbance(
        kind=kind or spec.kind,
        amplitude=spec.amplitude if amplitude is None else amplitude,
        period=spec.period,
        dt=design.mpc.dt,
        values=spec.values,
        seed=spec.seed,
        bound=design.limits.heave_max,
    )
