"""The last-resort safe command: pitch up at q_bar and keep the surge that climbs against the worst heave.

Symbols (the model comes from :mod:`rnmpc_verify.model`, never retyped):

==============================  ========================================  ====================================
paper                           meaning                                   code
==============================  ========================================  ====================================
z_dot (2)                       depth rate: a(theta, w) + b(theta) u      ``model.continuous()[1]``
w_bar (Assumption 1)            heave bound |w| <= w_bar                  ``limits.heave_max``
u_min, u_bar (14)               surge bounds                              ``limits.surge_min/max``
q_bar (14), theta_bar (13)      pitch-rate and pitch bounds               ``limits.pitch_rate_max``,
                                                                          ``pitch_max``
c                               guaranteed climb rate (a margin, m/s)     ``climb_margin``
==============================  ========================================  ====================================

The rule. The pitch rate is q_bar until theta_bar (exactly reached: q = (theta_bar - theta)/dt
on the last step). The surge is the smallest u in [u_min, u_bar] with z_dot <= -c for every
heave |w| <= w_bar and every pitch the vehicle passes through during the zero-order-hold
interval. For the model of Eq. (2), z_dot = -u sin(theta) + w cos(theta): affine in u and in w,
so the worst heave is a vertex of [-w_bar, w_bar] (here +w_bar, downward, for |theta| < 90 deg)
and the requirement is u >= (w_bar cos(theta) + c) / sin(theta) once theta > 0, i.e. u > w_bar
cot(theta) with the margin c. That requirement decreases in theta on (0, 90 deg), and theta moves
linearly during the hold, so the two ends of the hold bound it; the code takes the larger.
Where no surge within [u_min, u_bar] climbs (theta <= 0, or too small a pitch: for the preset
below about 10 deg), the surge is u_min: forward motion cannot buy a climb there, and the
slowest surge makes the least progress toward whatever is ahead (for theta <= 0 it also sinks
least). The coefficients a, b are taken from ``model.continuous()`` with sympy (an error, not a
guess, if z_dot is not affine in u and w).

Deviation from the issue's wording ("a safe pitch-up-and-slow command"): "slow" read as u_min
(0 m/s in the preset) is not safe under Assumption 1: a vehicle at rest sinks at w cos(theta)
whatever its pitch, and the closed-loop runs that collided did exactly that, sinking into the
seabed while holding the stop for 5 s and more. Here "slow" is the slowest surge that still
climbs, plus the margin c = ``CLIMB_MARGIN_FRACTION`` * w_bar (1.5 m/s for the preset).

The margin was measured (preset world, RNMPC closed loop, seeds 0-5 of heave_dynamics plus
constant, bang_bang and sinusoid heave: 9 runs; c as a fraction of w_bar): 0.05, 0.25, 0.5 and
1.5 each leave one collision (constant heave); 0.75 and 1.0 complete all 9, with 3 and 4 runs
dipping below d_min. On 10 held-out seeds (6-15) all of 0.25, 0.75 and 1.0 complete; 0.25 dips
below d_min in 2 runs, 0.75 and 1.0 in 1. A larger c climbs faster but with more surge, so it
also closes faster on whatever is ahead: the trade-off is not monotone.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from ..design import Design
from ..errors import DerivationError

__all__ = [
    "CLIMB_MARGIN_FRACTION",
    "SafeCommand",
    "climb_surge",
    "depth_rate",
    "safe_command",
    "safe_command_info",
]

#: guaranteed climb rate of the safe command as a fraction of w_bar (1.5 m/s for the preset); chosen
#: by a sweep over 0.05-1.5 on the preset's closed loop (see the module docstring)
CLIMB_MARGIN_FRACTION = 0.75


@cache
def _depth_rate_terms() -> tuple[Callable[[float, float], float], Callable[[float], float]]:
    """(a, b) with z_dot = a(theta, w) + b(theta) u, from ``model.continuous()`` (Eq. 2)."""
    import sympy as sp

    from .. import model

    u, q = model.U_SYM
    x, z, th = model.X_SYM
    w = model.W_SYM
    zdot = sp.expand(model.continuous()[1])
    b = sp.diff(zdot, u)
    a = zdot - b * u
    if u in a.free_symbols:  # simplify (~0.2 s) only where the plain difference keeps u
        a = sp.simplify(a)
    if sp.diff(b, u) != 0 or sp.diff(a, w, 2) != 0:
        raise DerivationError(
            f"safe command: z_dot = {zdot} is not affine in u and w; the climb "
            "rule needs a(theta, w) + b(theta) u with a affine in w"
        )
    extra = (a.free_symbols | b.free_symbols) - {th, w}
    if extra:
        raise DerivationError(
            f"safe command: z_dot = {zdot} depends on {sorted(map(str, extra))}; "
            "the climb rule expects a function of theta, w and u only"
        )
    return (sp.lambdify((th, w), a, modules="math"), sp.lambdify((th,), b, modules="math"))


def depth_rate(theta: float, u: float, w: float) -> float:
    """z_dot of Eq. (2) at pitch ``theta``, surge ``u``, heave ``w`` (positive: sinking)."""
    a, b = _depth_rate_terms()
    return float(a(theta, w) + b(theta) * u)


def climb_surge(design: Design, theta: float, climb_margin: float | None = None) -> float:
    """The smallest surge in [u_min, u_bar] with z_dot <= -climb_margin for every |w| <= w_bar at
    pitch ``theta``; ``inf`` where none exists. ``climb_margin`` defaults to
    ``CLIMB_MARGIN_FRACTION * w_bar``."""
    lim = design.limits
    c = CLIMB_MARGIN_FRACTION * lim.heave_max if climb_margin is None else float(climb_margin)
    if not (c >= 0 and math.isfinite(theta)):
        raise ValueError(f"climb_surge: need climb_margin >= 0 and a finite theta; got {c}, {theta}")
    a, b = _depth_rate_terms()
    # z_dot is affine in w: the worst heave is a vertex of [-w_bar, w_bar]
    a_max = max(a(theta, lim.heave_max), a(theta, -lim.heave_max))
    bu = b(theta)
    need = -c - a_max  # b u <= need
    lo, hi = lim.surge_min, lim.surge_max
    if bu < 0:
        lo = max(lo, need / bu)
    elif bu > 0:
        hi = min(hi, need / bu)
    elif need < 0:
        return math.inf
    return float(lo) if lo <= hi else math.inf


@dataclass(frozen=True)
class SafeCommand:
    """The safe command and what it guarantees over one hold interval."""

    u: np.ndarray  # [surge, pitch rate]
    climbs: bool  # z_dot <= -climb_margin for every |w| <= w_bar during the whole hold
    required_surge: float  # the climb surge over the hold (inf: none within the surge bounds)
    climb_margin: float  # c [m/s]
    theta_end: float  # pitch at the end of the hold [rad]


def safe_command_info(design: Design, theta: float, climb_margin: float | None = None) -> SafeCommand:
    """The safe command at pitch ``theta`` (see the module docstring), with its guarantee."""
    lim = design.limits
    dt = design.mpc.dt
    c = CLIMB_MARGIN_FRACTION * lim.heave_max if climb_margin is None else float(climb_margin)
    q = min(lim.pitch_rate_max, max(-lim.pitch_rate_max, (lim.pitch_max - theta) / dt))
    theta_end = theta + q * dt
    need = max(climb_surge(design, theta, c), climb_surge(design, theta_end, c))
    climbs = math.isfinite(need)
    surge = need if climbs else lim.surge_min
    return SafeCommand(np.array([surge, q]), climbs, need, c, float(theta_end))


def safe_command(design: Design, theta: float, climb_margin: float | None = None) -> np.ndarray:
    """[surge, pitch rate] of the safe command at pitch ``theta``: pitch up at q_bar until
    theta_bar, with the slowest surge that climbs against the worst heave (module docstring)."""
    if not math.isfinite(theta):  # nothing to pitch from: hold the pitch, slowest surge
        return np.array([design.limits.surge_min, 0.0])
    return safe_command_info(design, theta, climb_margin).u
