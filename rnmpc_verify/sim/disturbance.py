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
``sinusoid``           w = A sin(2 pi t / T)                                  A, T = period
``bang_bang``          w = A sign(sin(2 pi t / T)) (worst case: always at     A, T
                       the bound, switching)
``sequence``           user samples, each held for dt; the last is held on    values, dt
====================  =====================================================  ====================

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
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SimulationError

if TYPE_CHECKING:
    from ..design import Design

__all__ = ["Disturbance", "make_disturbance", "HEAVE_TIME_CONSTANT", "RUDDER_MAX", "RUDDER_HOLD"]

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
            w = a * np.sin(2 * np.pi * tt / self.period)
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
            return a * math.sin(2 * math.pi * t / self.period)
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
        return {
            "kind": self.kind,
            "amplitude": self.amplitude,
            "period": self.period,
            "dt": self.dt,
            "seed": self.seed,
            "values": list(self.values),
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
