"""The same floating-point answers on every x86-64 machine: numpy and OpenBLAS capped at AVX2.

numpy chooses its loops by the CPU when it is imported. On a CPU with AVX-512 its ``exp``,
``log1p``, ``arctan`` and ``arctan2`` are SVML loops that round differently from libm's, which
numpy uses on an AVX2 CPU; OpenBLAS picks its kernels the same way, and its AVX-512 kernels sum
a product in another order. A trajectory, a falsifier's counterexample or a solver's last digits
would then depend on the machine (seen: the loop golden's ``dynamics violated by 4.92`` against
3.71, and a counterexample's mirror image). So, before numpy is first imported, numpy's dispatch
is capped at x86-64-v3 (AVX2 + FMA) and OpenBLAS at its Haswell kernels: the code paths of the
machines the golden files were made on, available on every CPU that has AVX2 and FMA.

A variable the user has set is left as it is. :func:`numerics` says what took effect.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings
from importlib import metadata

__all__ = ["CAPPED", "fingerprint", "numerics"]

#: numpy's dispatch targets above x86-64-v3, by numpy's naming (2.4 named them by x86-64 level)
_ABOVE_V3_NEW = "X86_V4 AVX512_ICL AVX512_SPR"
_ABOVE_V3_OLD = (
    "AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"
)


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def _numpy_at_least_2_4() -> bool:
    try:
        major, minor = (int(p) for p in metadata.version("numpy").split(".")[:2])
    except (metadata.PackageNotFoundError, ValueError):
        return True
    return (major, minor) >= (2, 4)


def _cap() -> dict[str, str]:
    """The variables to set: only on x86-64 with AVX2 and FMA (a cap the CPU can run)."""
    if platform.machine().lower() not in ("x86_64", "amd64") or not {"avx2", "fma"} <= _cpu_flags():
        return {}
    return {
        "NPY_DISABLE_CPU_FEATURES": _ABOVE_V3_NEW if _numpy_at_least_2_4() else _ABOVE_V3_OLD,
        "OPENBLAS_CORETYPE": "Haswell",
    }


_NUMPY_FIRST = "numpy" in sys.modules
#: the variables this module set (a variable already in the environment is not among them); none
#: when numpy came first: this process is then uncapped, and its children (Dask workers) must match it
CAPPED: dict[str, str] = {}
for _k, _v in _cap().items():
    if _k not in os.environ and not _NUMPY_FIRST:
        os.environ[_k] = _v
        CAPPED[_k] = _v


def numerics() -> dict[str, object]:
    """What the floating-point code paths of this process are, read off numpy and OpenBLAS (not
    off the variables): the variables in force, numpy's dispatch targets above x86-64-v3 still
    enabled, the kernel family of each loaded OpenBLAS, and ``capped``: whether both are at AVX2
    (True), not (False), or not known here (None: another numpy layout, or no OpenBLAS loaded)."""
    out: dict[str, object] = {k: os.environ.get(k) for k in ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE")}
    above: list[str] | None
    try:
        import numpy
        from numpy._core._multiarray_umath import __cpu_features__ as feats

        major, minor = (int(p) for p in numpy.__version__.split(".")[:2])
        names = (_ABOVE_V3_NEW if (major, minor) >= (2, 4) else _ABOVE_V3_OLD).split()
        above = [n for n in names if feats.get(n)]
    except (ImportError, ValueError):  # another numpy layout: not known
        above = None
    cores = _openblas_cores()
    out["numpy_above_v3"], out["openblas_cores"] = above, cores
    known = above is not None and bool(cores)
    out["capped"] = (not above and set(cores.values()) <= {"Haswell"}) if known else None
    return out


def fingerprint() -> tuple[object, ...]:
    """What must agree between the process that re-runs a campaign row and the workers that ran it."""
    n = numerics()
    return n["numpy_above_v3"], tuple(sorted(set(_openblas_cores().values())))


def _openblas_cores() -> dict[str, str]:
    """The kernel family each loaded wheel's OpenBLAS chose (numpy's and scipy's), by library."""
    import ctypes
    import glob

    found: dict[str, str] = {}
    for pkg in ("numpy", "scipy"):
        path = getattr(sys.modules.get(pkg), "__file__", None)
        if not isinstance(path, str):
            continue
        libs = os.path.join(os.path.dirname(os.path.dirname(path)), f"{pkg}.libs")
        for lib in sorted(glob.glob(os.path.join(libs, "*openblas*"))):
            try:
                dll = ctypes.CDLL(lib)
            except OSError:
                continue
            for sym in (
                "scipy_openblas_get_corename64_",
                "scipy_openblas_get_corename",
                "openblas_get_corename",
            ):
                fn = getattr(dll, sym, None)
                if fn is not None:
                    fn.restype = ctypes.c_char_p
                    found[os.path.basename(lib)] = fn().decode("ascii", "replace")
                    break
    return found


# numpy came first: it read the variables when it was imported, so what took effect is read off
# numpy itself (a Dask worker imports numpy before this module, with the cap inherited: no warning)
if _NUMPY_FIRST and _cap() and "avx512f" in _cpu_flags() and numerics()["numpy_above_v3"] != []:
    warnings.warn(
        "numpy was imported before rnmpc_verify on an AVX-512 CPU, so its loops are not capped at AVX2: "
        "results may differ in the last bits from other machines' (import rnmpc_verify first, or set "
        + " and ".join(f"{k}={v!r}" for k, v in _cap().items())
        + ")",
        RuntimeWarning,
        stacklevel=2,
    )
