"""The exception family of rnmpc-verify.

Every error a user can cause is an :class:`RnmpcError`; each subclass is also the builtin
exception a Python caller would expect, so ``except ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "RnmpcError",
    "DesignError",
    "DerivationError",
    "CertificateError",
    "SolverError",
    "CompileTimeout",
    "SimulationError",
]


class RnmpcError(Exception):
    """Base class of every error raised on purpose by rnmpc-verify."""


class DesignError(RnmpcError, ValueError):
    """A design file or design value is invalid. The message names the key path and the value."""

    def __init__(self, message: str, key: str | None = None) -> None:
        super().__init__(message)
        self.key = key


class DerivationError(RnmpcError, ArithmeticError):
    """A symbolic derivation could not be carried out (e.g. a degenerate parameter)."""


class CertificateError(RnmpcError, ValueError):
    """A certificate or counterexample document is malformed or does not re-check."""


class SolverError(RnmpcError, RuntimeError):
    """A numerical solver failed in a way the caller must handle."""


class CompileTimeout(SolverError):
    """Compiling a solver ran past its hang guard: the run stops. A closed loop does not take it
    for one failed controller call (the next call would compile again, and pay the guard again,
    at every step), nor switch evaluators mid-run (the answers would depend on the load)."""


class SimulationError(RnmpcError, RuntimeError):
    """A closed-loop run could not be set up or continued."""
