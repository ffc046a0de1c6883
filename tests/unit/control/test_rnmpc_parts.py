"""The parts of the RNMPC split: one terminal-row definition for numpy and CasADi, bounded caches."""

from __future__ import annotations

import numpy as np
import pytest

from rnmpc_verify.control import solvers
from rnmpc_verify.control.solvers import LruCache
from rnmpc_verify.control.transcription import Ocp, terminal_bounds, terminal_rows
from rnmpc_verify.design import load_preset


def test_terminal_rows_agree_between_numpy_and_the_nlp():
    import casadi as ca

    d = load_preset()
    N = d.mpc.horizon
    ocp = Ocp(d, np.zeros(N + 1), np.zeros(N + 1), 2, 1.0)
    fn = ca.Function("t", [ocp.X[N], ocp.p], [ocp.terminal])
    P = np.array(d.mpc.P)
    rng = np.random.default_rng(3)
    for _ in range(20):
        xn, tgt = rng.normal(size=3) * 50, rng.normal(size=3) * 50
        p = np.concatenate([tgt, np.zeros(6)])
        sym = np.array(fn(xn, p)).ravel()
        e = xn - tgt
        num = np.array(terminal_rows(xn, e, lambda v: v @ P @ v))
        np.testing.assert_allclose(sym, num, rtol=1e-13, atol=1e-12)
    lo, hi = terminal_bounds(d, 2.0)
    assert lo.shape == hi.shape == (6,) and hi[0] == 2.0 and hi[5] == d.terminal.pitch_max


def test_lru_cache_is_bounded_and_keeps_the_recent():
    c: LruCache[int, int] = LruCache(3)
    made = []
    for k in (1, 2, 3, 1, 4):
        c.get_or_make(k, lambda k=k: made.append(k) or k * 10)
    assert len(c) == 3 and 2 not in c and 1 in c and made == [1, 2, 3, 4]
    with pytest.raises(ValueError):
        LruCache(0)


def test_module_caches_are_bounded():
    assert solvers._SOLVERS.maxsize == solvers.SOLVER_CACHE_SIZE
    assert solvers._TRANSCRIPTIONS.maxsize == solvers.TRANSCRIPTION_CACHE_SIZE


def test_the_controller_has_no_test_hook():
    from rnmpc_verify.control.rnmpc import RNMPC

    assert not hasattr(RNMPC, "force_failures")


def test_the_buffer_registry_is_bounded(monkeypatch):
    import casadi as ca

    from rnmpc_verify.control import codegen

    monkeypatch.setattr(codegen, "REGISTRY_SIZE", 4)
    x = ca.SX.sym("x")
    fns = [ca.Function(f"f{i}", [x], [x * i]) for i in range(7)]
    bufs = [codegen.BufferedFunction.of(f) for f in fns]
    assert len(codegen.BufferedFunction._registry) <= 4
    assert codegen.BufferedFunction.of(fns[-1]) is bufs[-1]          # recent ones are kept
    (y,), _ = bufs[2](np.array([3.0]))                                 # an evicted one still works
    assert y[0] == 6.0


def test_a_compile_past_its_hang_guard_stops_instead_of_switching_evaluator(monkeypatch, tmp_path):
    """Determinism by work: a C compile slowed past COMPILE_TIMEOUT_S (a loaded machine) used to hand
    back CasADi's own evaluation, whose last digits may differ from the compiled solver's; now the run
    stops and says so. A compile that fails outright still falls back (that is the environment, not
    the clock)."""
    import subprocess

    import casadi as ca

    from rnmpc_verify.control import codegen
    from rnmpc_verify.errors import SolverError

    monkeypatch.setenv("RNMPC_VERIFY_CACHE", str(tmp_path))
    x = ca.SX.sym("x")
    fn = ca.Function("twice", [x], [2 * x])

    def slow(cmd, timeout):  # noqa: ANN001, ANN202
        raise subprocess.TimeoutExpired(cmd, timeout)

    monkeypatch.setattr(codegen, "_run_compiler", slow)
    with pytest.raises(SolverError, match="ran past"):
        codegen.compile_function(fn, "twice", compiler="/bin/true")
    assert not list((tmp_path / "codegen").glob("*.part"))

    def failing(cmd, timeout):  # noqa: ANN001, ANN202
        return subprocess.CompletedProcess(cmd, 1, "", "boom")

    monkeypatch.setattr(codegen, "_run_compiler", failing)
    res = codegen.compile_function(fn, "twice", compiler="/bin/true")
    assert not res.compiled and "C compile failed" in res.note


def test_a_compile_stopped_by_its_hang_guard_leaves_no_compiler_running(monkeypatch, tmp_path):
    """The hang guard killed only the compiler driver: gcc's cc1, compiling the solver of an
    N = 200 design on a loaded machine, went on as an orphan after the run had stopped. A
    stand-in compiler that starts a child and waits: past the guard, the child is gone too."""
    import os
    import time

    import casadi as ca

    from rnmpc_verify.control import codegen
    from rnmpc_verify.errors import SolverError

    monkeypatch.setenv("RNMPC_VERIFY_CACHE", str(tmp_path))
    monkeypatch.setattr(codegen, "COMPILE_TIMEOUT_S", 1.0)
    pid_file = tmp_path / "child.pid"
    cc = tmp_path / "cc"
    cc.write_text(f"#!/bin/sh\nsleep 300 &\necho $! > {pid_file}\nwait\n")
    cc.chmod(0o755)
    x = ca.SX.sym("x")
    with pytest.raises(SolverError, match="ran past"):
        codegen.compile_function(ca.Function("thrice", [x], [3 * x]), "thrice", compiler=str(cc))
    child = int(pid_file.read_text())
    for _ in range(100):  # a hang guard (10 s) for the kill to land, not a timing
        try:
            with open(f"/proc/{child}/stat") as f:
                if f.read().split()[2] == "Z":  # killed, not yet reaped by init
                    break
        except FileNotFoundError:  # gone
            break
        time.sleep(0.1)
    else:
        os.kill(child, 9)
        raise AssertionError("the compiler's child outlived the hang guard")


def test_a_compile_past_its_hang_guard_stops_the_closed_loop(monkeypatch, tmp_path):
    """The closed loop took the guard's error for one failed controller call and went on with
    the fallback: the next call compiled again and paid the guard again, at every step (an
    N = 200 design's simulate compiled for 300 s a step, leaving a compiler behind each time).
    Now the run stops at the first, having compiled once."""
    import subprocess

    from rnmpc_verify.control import codegen, solvers
    from rnmpc_verify.errors import CompileTimeout
    from rnmpc_verify.sim.closed_loop import make_controller, simulate

    monkeypatch.setenv("RNMPC_VERIFY_CACHE", str(tmp_path))
    monkeypatch.setattr(solvers, "_SOLVERS", solvers.LruCache(8))  # no solver built by another test
    calls = []

    def slow(cmd, timeout):  # noqa: ANN001, ANN202
        calls.append(cmd)
        raise subprocess.TimeoutExpired(cmd, timeout)

    monkeypatch.setattr(codegen, "_run_compiler", slow)
    d = load_preset().replace("mission.waypoints", [[60.0, 1300.0]])
    with pytest.raises(CompileTimeout, match="ran past"):
        simulate(d, make_controller(d, "rnmpc"), name="rnmpc")
    assert len(calls) == 1
