"""The path-following formulation's conditions (``formulation = "path_following"``), in the
order of the JSON contract: the analogues of Theorems 1-3 and the leg switch
(:mod:`.conditions`), progress (:mod:`.progress`), the terrain (:mod:`.terrain`) and the
sensing of uncharted terrain (:mod:`.sensing`).

Each condition is one object in the module that states it (:mod:`.condition` says what every
one provides); this module only lists them, and ``theory.registry`` registers the list.
"""

from __future__ import annotations

from . import progress, sensing, terrain
from .conditions import ISS, LEG_SWITCH, RECURSIVE_FEASIBILITY, TERMINAL_INGREDIENTS

__all__ = ["CONDITIONS", "CHAIN"]

CONDITIONS = (
    TERMINAL_INGREDIENTS,
    RECURSIVE_FEASIBILITY,
    ISS,
    LEG_SWITCH,
    progress.CONDITION,
    terrain.CONDITION,
    sensing.CONDITION,
)

#: the guarantee's proof, in order (``rnmpc-verify prove``): terminal ingredients, recursive
#: feasibility, ISS, leg switch, progress, terrain; each step rests on earlier ones only (its
#: ``depends_on``). The sensing of uncharted terrain is a further claim on the chart's
#: complement, not a step of this chain.
CHAIN = (
    TERMINAL_INGREDIENTS,
    RECURSIVE_FEASIBILITY,
    ISS,
    LEG_SWITCH,
    progress.CONDITION,
    terrain.CONDITION,
)
