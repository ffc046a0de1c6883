"""The trusted checking kernel: grammar, exact arithmetic, certificate checks, claim binding.

Small on purpose and independent of the code that produces evidence: it imports no solver and
no certificate engine, evaluates nothing it parses, and rebuilds every claim from the design
(:mod:`.claims`) before it looks at a proof (:mod:`.certs`, :mod:`.sos_check`); a closed form's
verdict is proved from its exact margin terms (:mod:`.margins`).

Two tiers. The arithmetic (:mod:`.expr`, :mod:`.arith`, :mod:`.margins`) imports nothing of the
toolkit but its errors: the statements (``theory``, the path-following conditions) settle an
exact sign with it, so it lies below them. The binding and the re-check (:mod:`.claims`,
:mod:`.recheck`, :mod:`.tolerance`) rebuild claims through the registry, so they lie above the
statements. This package therefore loads :mod:`.recheck` only when one of its names is asked
for: importing :mod:`.margins` must not pull the registry in (an import cycle through
``theory``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .recheck import (
        REJECTED,
        UNVERIFIED,
        VERIFIED,
        Line,
        RecheckReport,
        recheck_check_document,
        recheck_path,
    )

    recheck_file = recheck_path

__all__ = [
    "recheck_check_document",
    "recheck_path",
    "recheck_file",
    "RecheckReport",
    "Line",
    "VERIFIED",
    "REJECTED",
    "UNVERIFIED",
]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import recheck

        # the public API's name for recheck_path: the bound re-check of a check document file
        value = recheck.recheck_path if name == "recheck_file" else getattr(recheck, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
