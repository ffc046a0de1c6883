"""What every benchmark prints beside its figures: CPU time with wall time, and the load average.

On a shared machine the wall clock measures the share of the cores a run got; the CPU time
(user + sys of this process, and of its finished children where a benchmark runs subprocesses)
measures the work. Both are printed, with the load average over the run, so that a figure can be
read for what it is. Benchmarks are scripts, never timed tests.
"""

from __future__ import annotations

import compileall
import os
import resource
import time
from dataclasses import dataclass
from pathlib import Path


def load_average() -> str:
    """The 1, 5 and 15 minute load averages and the core count, as one phrase."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def machine_line() -> str:
    return f"machine: {load_average()} (above the core count: other work shared the cores)"


def precompile(tree: Path) -> str:
    """Compile ``tree``'s package to bytecode ahead (compileall), so that each fresh process a
    benchmark starts reads it, as from an installed package; a phrase for the header.

    Why: where PYTHONDONTWRITEBYTECODE is set (this machine sets it), an editable install's
    modules are compiled from source again by every process, never cached: a few tenths of a
    second of CPU per command, which a benchmark would count as the command's work. Python still
    reads bytecode compiled ahead under that setting (it only stops writing it)."""
    ok = compileall.compile_dir(str(tree / "rnmpc_verify"), quiet=2)
    flag = "set" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "not set"
    return f"bytecode of {tree.name}/rnmpc_verify compiled ahead ({'ok' if ok else 'FAILED'}; PYTHONDONTWRITEBYTECODE {flag})"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


@dataclass
class Span:
    """Wall and CPU seconds of a block (``with Span() as s: ...``; then ``s.wall``, ``s.cpu``).

    ``cpu`` is this process's user + sys time plus that of the children that finished inside
    the block (subprocess runs)."""

    wall: float = 0.0
    cpu: float = 0.0

    def __enter__(self) -> Span:
        self._t = time.perf_counter()
        self._c = time.process_time() + _children_cpu()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self._t
        self.cpu = time.process_time() + _children_cpu() - self._c

    def __str__(self) -> str:
        return f"{self.cpu:.3f} s CPU, {self.wall:.3f} s wall"
