"""Importing rnmpc_verify caps numpy's loops and OpenBLAS's kernels at AVX2 (``rnmpc_verify._numerics``),
so a trajectory or a counterexample is the same bits on an AVX-512 machine as on an AVX2 one.

Each case runs in a fresh interpreter: the cap acts only before numpy's first import.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import pytest

from rnmpc_verify._numerics import _cpu_flags

X86_AVX2 = platform.machine().lower() in ("x86_64", "amd64") and {"avx2", "fma"} <= _cpu_flags()
needs_x86 = pytest.mark.skipif(not X86_AVX2, reason="the cap applies to x86-64 CPUs with AVX2 and FMA")

_LIBM = """
import math, json, numpy as np
g = np.random.default_rng(5)
a, b = g.uniform(-4, 4, 20_000), g.uniform(-2000, 2000, 20_000)
pairs = {
    "exp": (np.exp(a), [math.exp(x) for x in a]),
    "log1p": (np.log1p(np.abs(a)), [math.log1p(abs(x)) for x in a]),
    "arctan": (np.arctan(a), [math.atan(x) for x in a]),
    "arctan2": (np.arctan2(a, b), [math.atan2(x, y) for x, y in zip(a, b)]),
    "cos": (np.cos(a), [math.cos(x) for x in a]),
    "sin": (np.sin(a), [math.sin(x) for x in a]),
}
print(json.dumps({k: int((u != np.array(v)).sum()) for k, (u, v) in pairs.items()}))
"""


def _run(code: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    base = {k: v for k, v in os.environ.items() if k not in ("NPY_DISABLE_CPU_FEATURES", "OPENBLAS_CORETYPE")}
    return subprocess.run(
        [sys.executable, "-c", code], env={**base, **(env or {})}, capture_output=True, text=True, check=True
    )


@needs_x86
def test_numpys_transcendentals_are_libms_after_import():
    """numpy's exp, log1p, arctan and arctan2 are libm's, bit for bit, once rnmpc_verify is imported
    (on an AVX-512 CPU the uncapped SVML loops differ from libm in a few per cent of the values)."""
    got = json.loads(_run("import rnmpc_verify\n" + _LIBM).stdout)
    assert got == dict.fromkeys(got, 0)


@needs_x86
def test_the_cap_is_in_force_in_the_process_and_its_children():
    out = _run(
        "import json, rnmpc_verify, numpy, scipy.linalg, os\n"
        "from rnmpc_verify._numerics import numerics\n"
        "print(json.dumps(numerics()))"
    )
    n = json.loads(out.stdout)
    assert n["capped"] is True
    assert n["numpy_above_v3"] == []
    assert n["openblas_cores"] and set(n["openblas_cores"].values()) == {"Haswell"}
    # a subprocess (a dask worker, the CLI under a test) inherits the variables
    child = _run(
        "import os; print(os.environ['OPENBLAS_CORETYPE'])", {"OPENBLAS_CORETYPE": n["OPENBLAS_CORETYPE"]}
    )
    assert child.stdout.strip() == "Haswell"


@needs_x86
def test_a_users_own_setting_is_kept():
    out = _run(
        "import json, rnmpc_verify\nfrom rnmpc_verify._numerics import CAPPED, numerics\n"
        "print(json.dumps([CAPPED, numerics()['OPENBLAS_CORETYPE']]))",
        {"OPENBLAS_CORETYPE": "Sandybridge"},
    )
    capped, core = json.loads(out.stdout)
    assert "OPENBLAS_CORETYPE" not in capped and core == "Sandybridge"
    assert "NPY_DISABLE_CPU_FEATURES" in capped


@pytest.mark.skipif(not (X86_AVX2 and "avx512f" in _cpu_flags()), reason="needs an AVX-512 CPU")
def test_numpy_imported_first_on_avx512_is_said_and_reported_uncapped():
    """numpy first: the process stays uncapped, says so, reports capped False (read off numpy and
    OpenBLAS, not off the variables), and sets nothing, so that its children match it."""
    out = _run(
        "import warnings, json, os; warnings.simplefilter('always')\n"
        "import numpy, scipy.linalg, rnmpc_verify\n"
        "from rnmpc_verify._numerics import CAPPED, numerics\n"
        "print(json.dumps([CAPPED, numerics()['capped'], os.environ.get('OPENBLAS_CORETYPE')]))"
    )
    assert "numpy was imported before rnmpc_verify on an AVX-512 CPU" in out.stderr
    assert json.loads(out.stdout) == [{}, False, None]


@needs_x86
def test_numpy_imported_first_under_the_inherited_cap_is_not_warned():
    """A Dask worker imports numpy before rnmpc_verify, with the cap inherited from its parent: its
    loops are capped, so nothing is said (the warning reads numpy's dispatch, not the order)."""
    cap = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR", "OPENBLAS_CORETYPE": "Haswell"}
    out = _run(
        "import warnings, json; warnings.simplefilter('always')\n"
        "import numpy, scipy.linalg, rnmpc_verify\n"
        "from rnmpc_verify._numerics import numerics\n"
        "print(json.dumps(numerics()['capped']))",
        cap,
    )
    assert "imported before rnmpc_verify" not in out.stderr
    assert json.loads(out.stdout) is True


@needs_x86
def test_capped_is_read_off_numpy_not_off_the_variables():
    """With numpy's variable emptied by the user, only OpenBLAS is capped: not capped."""
    out = _run(
        "import json, rnmpc_verify, numpy, scipy.linalg\nfrom rnmpc_verify._numerics import numerics\n"
        "print(json.dumps(numerics()))",
        {"NPY_DISABLE_CPU_FEATURES": ""},
    )
    n = json.loads(out.stdout)
    if "avx512f" in _cpu_flags():
        assert n["numpy_above_v3"] and n["capped"] is False
    else:
        assert n["numpy_above_v3"] == [] and n["capped"] is True


def test_no_cap_where_the_cpu_cannot_run_it(monkeypatch):
    """Off x86-64, or without AVX2 and FMA, nothing is set (Haswell kernels would not run there)."""
    from rnmpc_verify import _numerics

    monkeypatch.setattr(_numerics.platform, "machine", lambda: "aarch64")
    assert _numerics._cap() == {}
    monkeypatch.setattr(_numerics.platform, "machine", lambda: "x86_64")
    monkeypatch.setattr(_numerics, "_cpu_flags", lambda: {"sse2", "avx"})
    assert _numerics._cap() == {}
    monkeypatch.setattr(_numerics, "_cpu_flags", lambda: {"avx2", "fma"})
    assert _numerics._cap()["OPENBLAS_CORETYPE"] == "Haswell"
