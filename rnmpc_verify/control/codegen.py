"""Compile CasADi Functions to C once and cache the shared library.

A Function (here: a whole SQP solver, which CasADi can emit as self-contained C) is written to C,
the source is hashed, and the shared library is built with the system C compiler into
``$RNMPC_VERIFY_CACHE`` (default ``~/.cache/rnmpc_verify``) under a name carrying the hash. A
later run with the same source loads the cached library without compiling. Where no C compiler
is found, or compiling fails, the caller gets the original Function (CasADi's own virtual
machine evaluates it) and a note saying so: slower, and equal only up to rounding. A compile that
runs past :data:`COMPILE_TIMEOUT_S` stops the run with a :class:`~rnmpc_verify.errors.CompileTimeout`
instead: which evaluator runs must not depend on the machine's load.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import threading
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CompileTimeout

__all__ = [
    "BufferedFunction",
    "CompiledFunction",
    "cache_dir",
    "compile_function",
    "find_compiler",
    "casadi_include_dir",
    "casadi_static_lib",
]

_log = logging.getLogger(__name__)

#: -O2: measured on the real-loop sequence (212 calls, the primary solver alone, 7 interleaved
#: runs on the loaded 2-core machine, CPU time per pass: -O1 153-224 ms, -O2 128-143 ms, -O3
#: 162-177 ms), with every command bitwise the same: without -ffast-math and without FMA in the
#: target (no -march) GCC keeps IEEE order at any -O level. The price: a first compile of the
#: three slot counts takes ~26 s instead of ~16 s (once per configuration: the library is cached).
#: CASADI_MAX_NUM_THREADS: memory slots of a generated function (a buffer holds one for good).
#: buffered Functions kept by :meth:`BufferedFunction.of` (bounded: solvers come and go with designs)
REGISTRY_SIZE = 256

_CFLAGS = ("-O2", "-fPIC", "-shared", "-DCASADI_MAX_NUM_THREADS=8")
#: a hang guard for the C compiler [s]: past it the run stops and says so (never a silent fallback)
COMPILE_TIMEOUT_S = 300.0


@dataclass(frozen=True)
class CompiledFunction:
    function: Any  # casadi.Function: the compiled external, or the original on fallback
    compiled: bool  # True: a C shared library is behind ``function``
    library: str | None  # path of the shared library, when compiled
    cached: bool  # True: the library came from the cache (no compile this time)
    note: str  # what happened, for an event or a log line


def cache_dir() -> Path:
    """The cache folder: ``$RNMPC_VERIFY_CACHE`` or ``~/.cache/rnmpc_verify``."""
    env = os.environ.get("RNMPC_VERIFY_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "rnmpc_verify"


def find_compiler() -> str | None:
    """The C compiler to use: ``$CC`` if it resolves, else gcc, cc or clang on PATH."""
    for cand in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    return None


def casadi_include_dir() -> Path:
    """Headers CasADi ships for its solvers (generated QP solvers such as daqp include them)."""
    import casadi as ca

    return Path(ca.__file__).parent / "include"


def casadi_static_lib(name: str) -> Path | None:
    """A static library shipped inside the CasADi wheel (e.g. ``libdaqpstat.a``), if present."""
    import casadi as ca

    p = Path(ca.__file__).parent / name
    return p if p.exists() else None


def _run_compiler(cmd: list[str], timeout: float) -> subprocess.CompletedProcess[str]:
    """``cmd`` in a session of its own; past ``timeout`` the whole session is killed (the
    driver and what it started) and TimeoutExpired raised. subprocess.run's timeout killed only
    the driver: gcc's cc1 went on compiling an N = 200 solver as an orphan for minutes."""
    import signal

    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)  # the session's group: its id is the driver's pid
        proc.communicate()
        raise
    except BaseException:  # an interrupt: the compile does not outlive the run either
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def compile_function(
    fn: Any,
    name: str,
    compiler: str | None = "auto",
    include_dirs: tuple[str, ...] = (),
    link: tuple[str, ...] = (),
) -> CompiledFunction:
    """Generate C for ``fn``, compile it (or reuse the cached library) and load it.

    ``compiler``: "auto" finds one (:func:`find_compiler`); None forces CasADi's own evaluation.
    ``include_dirs``/``link``: extra ``-I`` folders and libraries (paths or ``-l`` flags).
    Never raises for a missing or failing compiler: the result says what was used.
    """
    import casadi as ca

    cc = find_compiler() if compiler == "auto" else compiler
    if cc is None:
        why = (
            "compiling disabled (compiler=None)"
            if compiler is None
            else "none found on PATH (set $CC or install gcc)"
        )
        note = f"{name}: no C compiler: {why}; using CasADi's own evaluation (slower, same answers)"
        _log.warning(note)
        return CompiledFunction(fn, False, None, False, note)

    with tempfile.TemporaryDirectory(prefix="rnmpc_cg_") as tmp:
        cname = f"{name}.c"
        gen = ca.CodeGenerator(cname, {"with_header": False})
        gen.add(fn)
        gen.generate(tmp + os.sep)
        src = Path(tmp, cname).read_bytes()
        extra = [f"-I{d}" for d in include_dirs]
        # casadi sets __version__ at import; its typing does not declare it
        version: str = ca.__version__  # type: ignore[attr-defined]
        digest = hashlib.sha256(
            src + version.encode() + " ".join((*_CFLAGS, *extra, *link)).encode()
        ).hexdigest()[:16]
        out_dir = cache_dir() / "codegen"
        lib = out_dir / f"{name}_{digest}.so"
        cached = lib.exists()
        if not cached:
            try:
                out_dir.mkdir(parents=True, exist_ok=True)
                # build beside the target, then rename: concurrent first uses never see half a file
                fd, part = tempfile.mkstemp(prefix=lib.name, suffix=".part", dir=out_dir)
                os.close(fd)
                try:
                    proc = _run_compiler(
                        [cc, *_CFLAGS, *extra, str(Path(tmp, cname)), "-o", part, *link, "-lm"],
                        COMPILE_TIMEOUT_S,
                    )
                except subprocess.TimeoutExpired as exc:
                    # the clock may stop a run, never pick its answers: falling back to the virtual
                    # machine here would make the trajectory depend on how loaded the machine was
                    os.unlink(part)
                    raise CompileTimeout(
                        f"{name}: compiling with {cc} ran past {COMPILE_TIMEOUT_S:g} s; stopped rather "
                        "than switching to CasADi's own evaluation mid-run (rerun, or pass compiler=None "
                        "to use CasADi's evaluation throughout)"
                    ) from exc
                if proc.returncode != 0:
                    os.unlink(part)
                    note = (
                        f"{name}: C compile failed ({cc}: {proc.stderr.strip()[:300]}); "
                        "using CasADi's own evaluation"
                    )
                    _log.warning(note)
                    return CompiledFunction(fn, False, None, False, note)
                os.replace(part, lib)
            except (OSError, subprocess.SubprocessError) as exc:
                note = f"{name}: could not compile into {out_dir} ({exc}); using CasADi's own evaluation"
                _log.warning(note)
                return CompiledFunction(fn, False, None, False, note)
    ext = ca.external(fn.name(), str(lib))
    how = "loaded from cache" if cached else f"compiled with {Path(cc).name}"
    return CompiledFunction(ext, True, str(lib), cached, f"{name}: {how}: {lib}")


class BufferedFunction:
    """Evaluate a CasADi Function through its zero-copy buffer interface (``Function.buffer``).

    Converting numpy arrays to CasADi matrices costs about 10 us per argument, more than the
    compiled solve itself; the buffer reads and writes numpy arrays in place. One buffer holds
    one of the Function's memory slots for its lifetime, and a generated library has a fixed
    number of them (``CASADI_MAX_NUM_THREADS``): so a Function gets exactly one BufferedFunction
    (:meth:`of`), is never called any other way afterwards, and evaluation is serialised by a lock.
    """

    #: one buffer per Function, the most recent ``REGISTRY_SIZE`` kept (an evicted one lives on
    #: with whoever holds it; a later :meth:`of` then makes a second buffer: one more memory slot)
    _registry: OrderedDict[int, BufferedFunction] = OrderedDict()
    _registry_lock = threading.Lock()

    def __init__(self, fn: Any) -> None:
        self.function = fn
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.outs = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        self._buf, self._eval = fn.buffer()
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, a.data)  # a.data is the array's memoryview
        for i, o in enumerate(self.outs):
            self._buf.set_res(i, o.data)
        self.lock = threading.Lock()

    @classmethod
    def of(cls, fn: Any) -> BufferedFunction:
        """The one BufferedFunction of ``fn`` (created on first use)."""
        with cls._registry_lock:
            bf = cls._registry.get(id(fn))
            if bf is None or bf.function is not fn:
                bf = cls(fn)
                cls._registry[id(fn)] = bf
                while len(cls._registry) > REGISTRY_SIZE:
                    cls._registry.popitem(last=False)
            else:
                cls._registry.move_to_end(id(fn))
            return bf

    def __call__(self, *args: np.ndarray | None) -> tuple[list[np.ndarray], int]:
        """Evaluate with ``args`` (copied in; None is zeros); returns copies of the outputs and the
        return code."""
        with self.lock:
            for dst, src in zip(self.args, args, strict=False):
                if src is None:
                    dst[:] = 0.0
                else:
                    np.copyto(dst, np.ravel(src))
            self._eval()
            return [o.copy() for o in self.outs], int(self._buf.ret())
