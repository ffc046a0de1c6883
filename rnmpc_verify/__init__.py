"""rnmpc-verify: check the robust NMPC of Yu, Qiao & Shen (IEEE T-ASE 2024) for a given design.

The public API is re-exported here by name; ``__all__`` is the contract (tested).
"""

from __future__ import annotations

from . import model
from .design import Design, design_from_dict, load_design, load_preset
from .errors import (
    CertificateError,
    DerivationError,
    DesignError,
    RnmpcError,
    SimulationError,
    SolverError,
)
from .settings import FAILS, HOLDS, INCONCLUSIVE

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "model",
    "Design",
    "design_from_dict",
    "load_design",
    "load_preset",
    "RnmpcError",
    "DesignError",
    "DerivationError",
    "CertificateError",
    "SolverError",
    "SimulationError",
    "HOLDS",
    "FAILS",
    "INCONCLUSIVE",
]
