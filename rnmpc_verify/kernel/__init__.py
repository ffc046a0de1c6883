"""The trusted checking kernel: grammar, exact arithmetic, certificate checks, claim binding.

Small on purpose and independent of the code that produces evidence: it imports no solver and
no certificate engine, evaluates nothing it parses, and rebuilds every claim from the design
(:mod:`.claims`) before it looks at a proof (:mod:`.certs`, :mod:`.sos_check`); a closed form's
verdict is proved from its exact margin terms (:mod:`.margins`).
"""

from __future__ import annotations

from .recheck import REJECTED, UNVERIFIED, VERIFIED, Line, RecheckReport, recheck_check_document, recheck_path

#: the public API's name for :func:`recheck_path`: the bound re-check of a check document file.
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
