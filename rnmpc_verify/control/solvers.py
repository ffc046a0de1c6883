"""Solver factory and bounded caches for the transcriptions of Eq. (9).

Solvers (``kind``): ``"sqp_qrqp_codegen"`` (default: CasADi ``sqpmethod`` with the ``qrqp``
active-set QP, exact Hessian convexified by eigenvalue clipping, the whole solver generated as C,
compiled and cached by :mod:`.codegen`), ``"sqp_daqp_codegen"``, ``"sqp_qrqp"``, ``"sqp_daqp"``
(CasADi's virtual machine), ``"ipopt"``, ``"fatrop"``. All are called through CasADi's zero-copy
buffer interface (:class:`.codegen.BufferedFunction`).

:class:`SolverSet` owns the solver Functions of one controller (one per kind and slot count) and
is the one place a solve happens: a test injects a failing solver by handing the controller a
:class:`SolverSet` whose :meth:`SolverSet.solve` fails (the production class has no test hook).

Caches are bounded (least recently used out): the solver Functions and the transcriptions are
keyed on the configuration (weights, limits, radii, slot count), so a sweep over many designs in
one process keeps at most ``SOLVER_CACHE_SIZE`` solvers and ``TRANSCRIPTION_CACHE_SIZE``
transcriptions alive.
"""

from __future__ import annotations

import logging
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from ..errors import DesignError
from ..model import nominal_casadi
from .codegen import BufferedFunction, casadi_include_dir, casadi_static_lib, compile_function
from .transcription import TERMINAL_ROWS, SoftTranscription, Transcription

__all__ = [
    "SOLVERS",
    "DEFAULT_SOLVER",
    "SOLVER_CACHE_SIZE",
    "TRANSCRIPTION_CACHE_SIZE",
    "LruCache",
    "Solve",
    "SolveLimits",
    "SolverSet",
    "effective_limits",
    "SQP_MAX_ITER",
    "IPOPT_MAX_ITER",
    "QRQP_MAX_ITER",
    "build_solver",
    "sqp_options",
    "ipopt_options",
    "own_max_iter",
    "transcription",
    "soft_transcription",
    "roller",
]

_log = logging.getLogger(__name__)

SOLVERS = ("sqp_daqp_codegen", "sqp_qrqp_codegen", "sqp_daqp", "sqp_qrqp", "ipopt", "fatrop")
DEFAULT_SOLVER = "sqp_qrqp_codegen"
#: solver Functions kept per process (a configuration uses one per kind and slot count: ~6)
SOLVER_CACHE_SIZE = 64
#: transcriptions kept per process
TRANSCRIPTION_CACHE_SIZE = 32

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")
T = TypeVar("T")  # a transcription (paper or path-following form)


class LruCache(Generic[K, V]):
    """A dict with at most ``maxsize`` entries; the least recently used goes first."""

    def __init__(self, maxsize: int) -> None:
        if not (isinstance(maxsize, int) and maxsize >= 1):
            raise ValueError(f"LruCache: maxsize must be a positive integer, got {maxsize!r}")
        self.maxsize = maxsize
        self._d: OrderedDict[K, V] = OrderedDict()

    def get_or_make(self, key: K, make: Callable[[], V]) -> V:
        if key in self._d:
            self._d.move_to_end(key)
            return self._d[key]
        value = make()
        self._d[key] = value
        while len(self._d) > self.maxsize:
            self._d.popitem(last=False)
        return value

    def __len__(self) -> int:
        return len(self._d)

    def __contains__(self, key: object) -> bool:
        return key in self._d


_SOLVERS: LruCache[tuple, tuple[Any, str]] = LruCache(SOLVER_CACHE_SIZE)
_TRANSCRIPTIONS: LruCache[tuple, Any] = LruCache(TRANSCRIPTION_CACHE_SIZE)
_ROLLERS: LruCache[tuple[float, int], Any] = LruCache(16)


def transcription(key: tuple, make: Callable[[], T]) -> T:
    """The hard transcription of a configuration ``key`` (built once, cached)."""
    return _TRANSCRIPTIONS.get_or_make(key, make)


def soft_transcription(key: tuple, make: Callable[[], SoftTranscription]) -> SoftTranscription:
    """The soft transcription of a configuration ``key`` (built once, cached)."""
    return _TRANSCRIPTIONS.get_or_make(key + ("soft",), make)


def roller(dt: float, N: int) -> Any:
    """``x0[3], U[2, N] -> X[3, N]``: N steps of the nominal map of Eq. (5)."""
    return _ROLLERS.get_or_make((dt, N), lambda: nominal_casadi(dt).mapaccum(N))


@dataclass(frozen=True)
class SolveLimits:
    """A bound on one solve's work, in iterations (never in time: an answer must not depend on
    the machine's load), and whether an IPOPT solve starts from the given multipliers.

    ``max_iter`` caps the solver's own iteration limit (SQP 40, IPOPT 100 without limits);
    ``warm_start``: IPOPT's ``warm_start_init_point`` with the previous answer's multipliers and
    a small initial barrier parameter, so a start near the previous plan is not pushed away from
    its active bounds; ``qp_max_iter`` caps the iterations of each qrqp QP inside an SQP (its
    own limit :data:`QRQP_MAX_ITER`; None: that limit).
    """

    max_iter: int
    warm_start: bool = False
    qp_max_iter: int | None = None

    def __post_init__(self) -> None:
        for name in ("max_iter", "qp_max_iter"):
            v = getattr(self, name)
            if name == "qp_max_iter" and v is None:
                continue
            if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
                raise DesignError(f"SolveLimits: {name} must be a positive integer, got {v!r}")


#: iteration limits of the solvers without :class:`SolveLimits`
SQP_MAX_ITER, IPOPT_MAX_ITER = 40, 100
#: iterations of one qrqp QP inside the SQP: qrqp's own default, so the solver is the one every
#: committed trajectory was computed with. Degenerate QPs near an infeasible NLP run all of them
#: (~20 ms a QP, 0.6 s for one controller call); 90 keeps the closed-loop goldens bitwise but changes
#: other trajectories (the preset's campaign scenario 2 by 1e-11 m), so it is not the default
QRQP_MAX_ITER = 1000


def own_max_iter(kind: str) -> int | None:
    """The iteration limit a solver of ``kind`` runs without :class:`SolveLimits` (None: fatrop,
    which offers no bound)."""
    return SQP_MAX_ITER if kind.startswith("sqp_") else IPOPT_MAX_ITER if kind == "ipopt" else None


def effective_limits(kind: str, limits: SolveLimits | None) -> SolveLimits | None:
    """``limits`` as they act on a solver of ``kind``: None where they change nothing (a bound at or
    above the solver's own limit, no warm start and no QP bound below qrqp's own), so that such a
    solve uses the same solver."""
    if limits is None:
        return None
    own = own_max_iter(kind)
    if own is None:
        return None  # fatrop: no bound offered
    warm = limits.warm_start and kind == "ipopt"
    qp = limits.qp_max_iter if kind.startswith("sqp_qrqp") else None
    qp = qp if qp is not None and qp < QRQP_MAX_ITER else None
    if limits.max_iter >= own and not warm and qp is None:
        return None
    return SolveLimits(min(own, limits.max_iter), warm, qp)


def sqp_options(
    qp: str = "qrqp", max_iter: int = SQP_MAX_ITER, qp_max_iter: int = QRQP_MAX_ITER
) -> dict[str, Any]:
    qopts: dict[str, Any] = {"error_on_fail": False}
    if qp == "qrqp":
        qopts |= {"print_iter": False, "print_header": False, "print_info": False, "max_iter": qp_max_iter}
    return {
        "qpsol": qp,
        "qpsol_options": qopts,
        "convexify_strategy": "eigen-clip",
        "max_iter": max_iter,
        "tol_pr": 1e-8,
        "tol_du": 1e-6,
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "print_time": False,
        "error_on_fail": False,
    }


def ipopt_options(max_iter: int = IPOPT_MAX_ITER, warm_start: bool = False) -> dict[str, Any]:
    opts: dict[str, Any] = {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "ipopt.max_iter": max_iter,
        "ipopt.constr_viol_tol": 1e-8,
        "ipopt.tol": 1e-8,
        "error_on_fail": False,
    }
    if warm_start:
        opts |= {
            "ipopt.warm_start_init_point": "yes",
            "ipopt.mu_init": 1e-4,
            "ipopt.warm_start_bound_push": 1e-6,
            "ipopt.warm_start_slack_bound_push": 1e-6,
            "ipopt.warm_start_mult_bound_push": 1e-6,
        }
    return opts


def build_solver(
    tr: Transcription | SoftTranscription,
    kind: str,
    key: tuple,
    compiler: str | None,
    limits: SolveLimits | None = None,
) -> tuple[Any, str]:
    """A solver Function for ``kind`` (with ``limits``), built once per process and configuration;
    (function, note)."""
    limits = effective_limits(kind, limits)
    return _SOLVERS.get_or_make(
        key + (kind, compiler) + ((limits,) if limits else ()),
        lambda: _make_solver(tr, kind, compiler, limits),
    )


def _make_solver(
    tr: Any, kind: str, compiler: str | None, limits: SolveLimits | None = None
) -> tuple[Any, str]:
    import casadi as ca

    note = ""
    if kind.startswith("sqp_"):
        qp = kind.split("_")[1]
        name = f"rnmpc_sqp_{qp}"
        max_iter, qp_iter = SQP_MAX_ITER, QRQP_MAX_ITER
        if limits is not None:  # effective: below SQP_MAX_ITER, or a QP bound below qrqp's own
            max_iter = limits.max_iter
            if max_iter < SQP_MAX_ITER:
                name += f"_it{max_iter}"
            if limits.qp_max_iter is not None:
                qp_iter = limits.qp_max_iter
                name += f"_qp{qp_iter}"
        fn = ca.nlpsol(name, "sqpmethod", tr.nlp, sqp_options(qp, max_iter, qp_iter))
        if kind.endswith("_codegen"):
            inc: tuple[str, ...] = ()
            link: tuple[str, ...] = ()
            if qp == "daqp":
                # the generated daqp solver includes daqp's headers and links its static library,
                # both shipped in the CasADi wheel; the .so is then self-contained
                lib = casadi_static_lib("libdaqpstat.a")
                inc, link = (str(casadi_include_dir()),), ((str(lib),) if lib else ("-ldaqp",))
            res = compile_function(fn, name, compiler=compiler, include_dirs=inc, link=link)
            fn, note = res.function, res.note
            if not res.compiled:
                note = "codegen_unavailable: " + note
    elif kind == "ipopt":
        opts = ipopt_options()
        if limits is not None:  # effective: below IPOPT_MAX_ITER or a warm start
            opts = ipopt_options(limits.max_iter, limits.warm_start)
        fn = ca.nlpsol("rnmpc_ipopt", "ipopt", tr.nlp, opts)
    elif kind == "fatrop":
        # fatrop needs the stage structure spelled out: rows per stage are the gap, then the
        # stage's own constraints (see Transcription); x_N carries the terminal rows too
        fn = ca.nlpsol(
            "rnmpc_fatrop",
            "fatrop",
            tr.nlp,
            {
                "structure_detection": "manual",
                "N": tr.N,
                "nx": [3] * (tr.N + 1),
                "nu": [2] * tr.N + [0],
                "ng": [0] + [tr.M] * (tr.N - 1) + [tr.M + TERMINAL_ROWS],
                "equality": tr.equality,
                "fatrop.print_level": 0,
                "print_time": False,
                "error_on_fail": False,
                "fatrop.tol": 1e-8,
            },
        )
    else:
        raise DesignError(f"RNMPC: unknown solver {kind!r}; choose one of {SOLVERS}")
    return fn, note


@dataclass(frozen=True, eq=False)
class Solve:
    """One solver call: the answer (still to be checked) or why there is none."""

    w: np.ndarray | None  # decision vector, None on failure
    lam_x: np.ndarray | None
    lam_g: np.ndarray | None
    failure: str | None  # None: an answer came back
    time_s: float  # wall time of the call [s]


class SolverSet:
    """The solver Functions of one controller, by (kind, key), and the one place a solve runs.

    ``solve(stage, kind, problem, key, *args)``: ``stage`` names the step of the fallback chain
    (``"sqp_qrqp_codegen"``, ``"cold"``, ``"ipopt_warm"``, ``"ipopt_cold"``, ``"soft:warm"``,
    ``"soft:cold"``), ``kind`` the solver; the last argument, ``limits``, bounds a fallback's
    iterations (:class:`SolveLimits`; None: the solver's own limit). A CasADi error is a failed
    solve, never a crash.
    """

    def __init__(self, compiler: str | None = "auto") -> None:
        self.compiler = compiler
        self._fns: dict[tuple, BufferedFunction] = {}
        #: notes of builds since the last :meth:`take_notes` (compiles, cache loads, fallbacks)
        self.notes: list[str] = []

    def function(
        self, kind: str, problem: Any, key: tuple, limits: SolveLimits | None = None
    ) -> BufferedFunction:
        """The buffered solver for ``kind`` (with ``limits``) on ``problem`` (built, compiled or
        loaded once)."""
        limits = effective_limits(kind, limits)
        bf = self._fns.get((kind, key, limits))
        if bf is None:
            # IPOPT is never generated: the compiler matters only for *_codegen
            cc = self.compiler if kind.endswith("_codegen") else None
            fn, note = build_solver(problem, kind, key, cc, limits)
            bf = BufferedFunction.of(fn)
            self._fns[(kind, key, limits)] = bf
            if note:
                _log.info(note)
                self.notes.append(note)
        return bf

    def take_notes(self) -> list[str]:
        notes, self.notes = self.notes, []
        return notes

    def solve(
        self,
        stage: str,
        kind: str,
        problem: Any,
        key: tuple,
        w0: np.ndarray,
        p: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        ubg: np.ndarray,
        lam_x: np.ndarray | None,
        lam_g: np.ndarray | None,
        limits: SolveLimits | None = None,
    ) -> Solve:
        fn = self.function(kind, problem, key, limits)
        t0 = time.perf_counter()
        try:
            (w, _f, _g, lx, lg, _lp), _ret = fn(w0, p, lbx, ubx, lbg, ubg, lam_x, lam_g)
        except RuntimeError as exc:
            _log.debug("RNMPC %s raised: %s", stage, exc)
            return Solve(None, None, None, f"{exc}", time.perf_counter() - t0)
        return Solve(w, lx, lg, None, time.perf_counter() - t0)
