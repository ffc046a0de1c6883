"""rnmpc-verify: check the robust NMPC of Yu, Qiao & Shen (IEEE T-ASE 2024) for a given design.

The public API is re-exported here by name; ``__all__`` is the contract (tested).
"""

from __future__ import annotations

# before anything imports numpy: the same loops on every x86-64 machine (see _numerics)
from . import _numerics  # noqa: F401  # isort: skip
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

# Names whose modules pull in CasADi or the simulator load on first use, so that
# `rnmpc-verify design show` and `check` do not pay for them.
_LAZY = {
    "RNMPC": "rnmpc_verify.control",
    "DVA": "rnmpc_verify.control",
    "check_plan": "rnmpc_verify.control",
    "Observation": "rnmpc_verify.control",
    "ControlOutput": "rnmpc_verify.control",
    "Circle": "rnmpc_verify.control",
    "simulate": "rnmpc_verify.sim",
    "compare": "rnmpc_verify.sim",
    "Trajectory": "rnmpc_verify.sim",
    "make_world": "rnmpc_verify.sim",
    "make_disturbance": "rnmpc_verify.sim",
    "MultibeamSonar": "rnmpc_verify.sim",
    "ForallProblem": "rnmpc_verify.certify",
    "Decision": "rnmpc_verify.certify",
    "decide": "rnmpc_verify.certify",
    "run_checklist": "rnmpc_verify.certify.checklist",
    "recheck_file": "rnmpc_verify.kernel",
    "RecheckReport": "rnmpc_verify.kernel",
    "check_proofs_file": "rnmpc_verify.certify.evidence",
    "write_report": "rnmpc_verify.report.writer",
    "RecheckResult": "rnmpc_verify.certify.evidence",
    "Checklist": "rnmpc_verify.certify.checklist",
    "tightening_radii": "rnmpc_verify.theory.lemma1",
    "terminal_parameters": "rnmpc_verify.theory.eq23",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'rnmpc_verify' has no attribute {name!r}")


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
    *_LAZY,
]
