"""Admissible adversarial heave: profiles with |w(t)| <= w_bar at every instant, on the design's
own world from the mission start (``campaign --adversarial-heave``).

Let w_bar denote ``limits.heave_max``, dt ``mpc.dt`` and t_max the closed loop's horizon
(:func:`.scenario.run_horizon`). Profile i of a family of n (``--scenarios n``) is fixed by
(seed, i) alone, so row i is the same whoever runs it; the families, in row order:

==============  ==========================================================  =====================
family           profile                                                     parameters
==============  ==========================================================  =====================
held             w = +w_bar, w = -w_bar for the whole run                    2 profiles
feedback         state feedback held per control interval                   the laws of
                 (``sim.disturbance.StateFeedbackHeave``): w_k = -w_bar      ``FEEDBACK_LAWS``
                 sign(q_k), w_k = w_bar sign(e_k)
square           bang-bang +-w_bar from sign s, switching every T/2          T on a grid of
                 (the switches integrated exactly: ``sim.plant``)            [2, 40] s, s = +-1
sinusoid         w = w_bar sin(2 pi t / T + phi)                             T log-spaced in
                                                                             [2, 60] s, phi in
                                                                             {0, pi/2, pi, 3pi/2}
random           piecewise constant: segments of U(dt, 20 s), values         default_rng([seed,
                 U(-w_bar, w_bar) (even i) or +-w_bar (odd i: bang-bang       i])
                 at random times)
==============  ==========================================================  =====================

After the fixed profiles (held, feedback) the rest of n is split 40 / 30 / 30 % over square,
sinusoid and random. The CMA-ES searches (``--falsify B``) come on top: B candidates minimising
the clearance robustness and B minimising 1 - max_k |e_k| / e_bar (the run monitor's ratio),
each candidate a row (``source = "falsify"``), over :mod:`.falsify`'s piecewise-constant space.
These rows are not i.i.d. draws: they are counted (the summary's monitor counts), never turned
into a violation bound.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import RnmpcError
from ..sim.disturbance import FEEDBACK_LAWS
from .scenario import CHART_WORLD, Scenario, run_horizon

if TYPE_CHECKING:
    from ..design import Design

__all__ = [
    "ADVERSARIAL_DISTRIBUTION",
    "FAMILY",
    "SOURCE",
    "adversarial_scenarios",
    "family_counts",
    "SQUARE_PERIODS",
    "SINE_PERIODS",
    "SEGMENT_MAX",
]

FAMILY = "adversarial_heave"
#: the ``source`` of a family row (not an i.i.d. draw: no violation bound counts it)
SOURCE = "adversarial"
SQUARE_PERIODS = (2.0, 40.0)  # [s]
SINE_PERIODS = (2.0, 60.0)  # [s]
SINE_PHASES = (0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi)
SEGMENT_MAX = 20.0  # [s]
FEEDBACK = ("against_pitch_rate", "along_cross_track")

ADVERSARIAL_DISTRIBUTION = {
    "family": "admissible adversarial heave, |w(t)| <= w_bar at every instant, on the design's own "
    "world from the mission start (no random world, no start offset)",
    "held": "w = +w_bar and w = -w_bar for the whole run",
    "feedback": "; ".join(FEEDBACK_LAWS[k] for k in FEEDBACK) + " (A = w_bar, held per control interval)",
    "square": f"bang-bang +-w_bar, periods on a grid of [{SQUARE_PERIODS[0]:g}, {SQUARE_PERIODS[1]:g}] s, "
    "both starting signs",
    "sinusoid": f"w_bar sin(2 pi t / T + phi), T log-spaced in [{SINE_PERIODS[0]:g}, {SINE_PERIODS[1]:g}] s, "
    "phi in {0, pi/2, pi, 3 pi/2}",
    "random": f"piecewise constant, segments U(dt, {SEGMENT_MAX:g}) s, values U(-w_bar, w_bar) or +-w_bar "
    "(alternate rows), seeded by default_rng([seed, row])",
    "falsify": "CMA-ES over piecewise-constant heave in [-w_bar, w_bar]: min clearance robustness, and "
    "min 1 - max |e_k| / e_bar, every candidate a row",
    "independence": "deterministic families: counted, never a statistical bound",
}


def family_counts(n: int) -> dict[str, int]:
    """How many of n profiles each family gets (the fixed ones first)."""
    if not (isinstance(n, int) and n >= 1):
        raise RnmpcError(f"--scenarios must be an integer >= 1 for the adversarial family; got {n!r}")
    out = {"held": min(n, 2)}
    out["feedback"] = min(n - out["held"], len(FEEDBACK))
    rest = n - out["held"] - out["feedback"]
    out["square"] = int(round(0.4 * rest))
    out["sinusoid"] = int(round(0.3 * rest))
    out["random"] = rest - out["square"] - out["sinusoid"]
    return out


def _scenario(design: Design, index: int, seed: int, controller: str, **heave: object) -> Scenario:
    base = {
        "heave_amplitude": design.limits.heave_max,
        "heave_sign": 1.0,
        "heave_period": 0.0,
        "heave_seed": 0,
        "heave_values": (),
        "heave_segment": 0.0,
        "heave_phase": 0.0,
        "heave_law": "",
    }
    base.update(heave)
    return Scenario(
        index=int(index),
        seed=int(seed),
        controller=controller,
        **CHART_WORLD,
        start_dz=0.0,
        start_pitch=0.0,
        source=SOURCE,
        world_kind="design",
        **base,  # type: ignore[arg-type]
    )


def _grid(lo: float, hi: float, m: int, log: bool = False) -> list[float]:
    if m <= 0:
        return []
    if m == 1:
        return [lo]
    if log:
        return [float(v) for v in np.exp(np.linspace(math.log(lo), math.log(hi), m))]
    return [float(v) for v in np.linspace(lo, hi, m)]


def adversarial_scenarios(design: Design, n: int, seed: int, controller: str = "rnmpc") -> list[Scenario]:
    """The n profiles of the family (module doc), row order."""
    c = family_counts(n)
    wb, dt = design.limits.heave_max, design.mpc.dt
    out: list[Scenario] = []

    def add(**heave: object) -> None:
        out.append(_scenario(design, len(out), seed, controller, **heave))

    for sign in (1.0, -1.0)[: c["held"]]:
        add(heave_kind="held", heave_sign=sign)
    for law in FEEDBACK[: c["feedback"]]:
        add(heave_kind="feedback", heave_law=law)
    m = c["square"]
    periods = _grid(*SQUARE_PERIODS, (m + 1) // 2)
    for j in range(m):
        add(heave_kind="square", heave_period=periods[j // 2], heave_sign=1.0 if j % 2 == 0 else -1.0)
    m = c["sinusoid"]
    periods = _grid(*SINE_PERIODS, -(-m // len(SINE_PHASES)), log=True)
    for j in range(m):
        add(
            heave_kind="sinusoid",
            heave_period=periods[j // len(SINE_PHASES)],
            heave_phase=SINE_PHASES[j % len(SINE_PHASES)],
        )
    horizon = run_horizon(design)
    for _ in range(c["random"]):
        i = len(out)
        rng = np.random.default_rng([int(seed), i])
        seg = float(rng.uniform(dt, max(dt, SEGMENT_MAX)))
        k = int(math.ceil(horizon / seg)) + 1
        vals = rng.uniform(-wb, wb, k) if i % 2 == 0 else wb * rng.choice([-1.0, 1.0], k)
        vals = np.clip(vals, -wb, wb)
        add(
            heave_kind="piecewise",
            heave_amplitude=float(np.max(np.abs(vals))),
            heave_values=tuple(float(v) for v in vals),
            heave_segment=seg,
        )
    return out
