"""What every benchmark prints beside its figures: CPU time with wall time, and the load average.

On a shared machine the wall clock measures the share of the cores a run got; the CPU time
(user + sys of this process, and of its finished children where a benchmark runs subprocesses)
measures the work. Both are printed, with the load average over the run, so that a figure can be
read for what it is. Benchmarks are scripts, never timed tests.
"""

from __future__ import annotations

import os
import resource
import time
from dataclasses import dataclass


def load_average() -> str:
    """The 1, 5 and 15 minute load averages and the core count, as one phrase."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def machine_line() -> str:
    return f"machine: {load_average()} (above the core count: other work shared the cores)"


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
