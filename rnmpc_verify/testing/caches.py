"""Empty rnmpc-verify's process-wide memos, for test runners that fork a process whose memos are
already filled.

mutmut 3 runs each mutant's tests in a process forked from the one that ran the unmutated tests.
A memo filled there (a ``functools.cache``, or one of the module dictionaries below) still holds
the unmutated code's answer in the fork, so a mutant inside a memoised function is never run and
"survives". Clearing the memos at the start of each forked session makes every mutant compute:
this module is a pytest plugin (``-p rnmpc_verify.testing.caches``, in the project's pytest
options) whose session start clears them when ``MUTANT_UNDER_TEST`` is set (mutmut's runs only).
"""

from __future__ import annotations

import os
import sys
from typing import Any

__all__ = ["MEMOS", "clear_caches", "pytest_sessionstart"]

#: module-level dictionaries that memoise answers (not tables of the code), by module
MEMOS: dict[str, tuple[str, ...]] = {
    "rnmpc_verify.kernel.expr": ("_READ",),
    "rnmpc_verify.kernel.arith": ("_PROGRAMS",),
    "rnmpc_verify.sim.monitor": ("_BOUNDS",),
    "rnmpc_verify.control.pathfollow": ("_SETUPS",),
    "rnmpc_verify.certify.aggregate": ("_ALONE",),
    "rnmpc_verify.theory.lemma1": ("_SERIES",),
    "rnmpc_verify.pathfollow.sensing": ("_GEN", "_SEEN"),
    "rnmpc_verify.pathfollow.terrain": ("_SEEN",),
    "rnmpc_verify.pathfollow.conditions": ("_CACHE", "_SWITCH", "_SEEN"),
}


def clear_caches() -> int:
    """Clear every ``functools`` cache of a loaded rnmpc_verify module (module functions and
    class attributes) and the dictionaries of :data:`MEMOS`; returns how many were cleared."""
    n = 0
    for name, mod in list(sys.modules.items()):
        if mod is None or not (name == "rnmpc_verify" or name.startswith("rnmpc_verify.")):
            continue
        for attr, v in list(vars(mod).items()):
            if attr in MEMOS.get(name, ()) and isinstance(v, dict):
                v.clear()
                n += 1
            elif callable(getattr(v, "cache_clear", None)):
                v.cache_clear()
                n += 1
            elif isinstance(v, type) and v.__module__ == name:
                for member in vars(v).values():
                    clear = getattr(member, "cache_clear", None)
                    if callable(clear):
                        clear()
                        n += 1
    return n


def pytest_sessionstart(session: Any) -> None:
    """In a mutmut run (``MUTANT_UNDER_TEST`` set), start each session with empty memos."""
    if os.environ.get("MUTANT_UNDER_TEST"):
        clear_caches()
