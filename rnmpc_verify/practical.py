"""Practical ranges: the values a fix may propose for each parameter it varies.

The fix search (:mod:`.certify.fixsearch`) finds the smallest change of one key that makes a
condition hold, wherever it lies; a change nobody would make (a heave bound of 5.6e-5 m/s, a
sampling time of 0.13 ms, a horizon of 1 step) is then shown as "outside the practical range"
and is never the summary's "most useful change". The defaults below are an engineer's ranges
for a large AUV of the paper's kind; a design file overrides any of them in its optional
``[practical]`` section, in file units, as ``key = [low, high]``:

==============  =====================  ====================  =====================================
file key        parameter              default               unit, meaning
==============  =====================  ====================  =====================================
heave_max       limits.heave_max       [0.1, 5.0]            m/s: the heave the sea may bring
dt              mpc.dt                 [0.05, 10.0]          s: a sampling time a computer can keep
horizon         mpc.horizon            [3, 100]              steps of dt
epsilon         terminal.epsilon       [0.001, 100.0]        radius of the terminal set Phi
k1              terminal.k1            [-10.0, 10.0]         1/s: surge gain of kappa (19)
k2              terminal.k2            [-10.0, 10.0]         1/s: pitch-rate gain of kappa (19)
Q_scale         mpc.Q                  [0.001, 1000.0]       factor on the whole weight
R_scale         mpc.R                  [0.001, 1000.0]       factor on the whole weight
P_scale         mpc.P                  [0.001, 1000.0]       factor on the whole weight
==============  =====================  ====================  =====================================

A key left out keeps its default; ``[low, high]`` must be finite with ``low <= high``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["DEFAULT_RANGES", "FILE_KEYS", "practical_ranges", "check_practical", "in_range"]

#: parameter -> (low, high), in the unit the fix search reports (weights: the scale factor)
DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "limits.heave_max": (0.1, 5.0),
    "mpc.dt": (0.05, 10.0),
    "mpc.horizon": (3, 100),
    "terminal.epsilon": (1e-3, 100.0),
    "terminal.k1": (-10.0, 10.0),
    "terminal.k2": (-10.0, 10.0),
    "mpc.Q": (1e-3, 1e3),
    "mpc.R": (1e-3, 1e3),
    "mpc.P": (1e-3, 1e3),
}

#: the ``[practical]`` file key of each parameter
FILE_KEYS: dict[str, str] = {
    "heave_max": "limits.heave_max",
    "dt": "mpc.dt",
    "horizon": "mpc.horizon",
    "epsilon": "terminal.epsilon",
    "k1": "terminal.k1",
    "k2": "terminal.k2",
    "Q_scale": "mpc.Q",
    "R_scale": "mpc.R",
    "P_scale": "mpc.P",
}


def check_practical(section: Any, check: Any) -> None:
    """Validate a design file's ``[practical]`` table with the design's ``check(cond, path, msg)``."""
    if section is None:
        return
    check(isinstance(section, Mapping), "[practical]", "must be a table of key = [low, high]")
    for key, value in section.items():
        path = f"[practical].{key}"
        check(
            key in FILE_KEYS,
            path,
            f"is not a practical range; keys are {', '.join(FILE_KEYS)}",
        )
        ok = (
            isinstance(value, list)
            and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        )
        check(ok, path, f"must be [low, high] (two numbers); got {value!r}")
        lo, hi = float(value[0]), float(value[1])
        check(
            math.isfinite(lo) and math.isfinite(hi) and lo <= hi,
            path,
            f"must be finite with low <= high; got {value!r}",
        )


def practical_ranges(raw: Mapping[str, Any]) -> dict[str, tuple[float, float]]:
    """The practical range of every fix parameter for a design file (``Design.raw``)."""
    out = dict(DEFAULT_RANGES)
    section = raw.get("practical") if isinstance(raw, Mapping) else None
    for key, value in (section or {}).items():
        out[FILE_KEYS[key]] = (float(value[0]), float(value[1]))
    return out


def in_range(value: float, bounds: tuple[float, float]) -> bool:
    lo, hi = bounds
    return lo <= value <= hi
