"""Run a group's surviving (or unchecked) mutants again in ONE process against chosen tests, and
record the results in mutmut's results so that ``run.py GROUP --rescore`` scores them.

mutmut 3 forks a pytest run per mutant; on a loaded machine that is seconds of start-up and
collection per mutant. Its trampoline picks the mutant by name at every call
(``MUTANT_UNDER_TEST``), so one process can switch mutants between calls of the same test
functions: this script imports the tests from the group's scratch copy (``mutants/``), and for
each mutant calls each test: parametrised cases expanded from ``pytest.mark.parametrize``,
autouse fixtures of the module called first, ``tmp_path`` and ``monkeypatch`` provided, the
module's other fixtures computed once on the real code (so they must not depend on the mutated
module). A test that needs another fixture is left out, and so is one that fails on the real
code. The mutant is killed when a test raises (``pytest.skip`` is no failure), written as mutmut
writes a failing pytest run (exit code 1); one that runs past ``--timeout`` CPU seconds is
mutmut's timeout (36). A mutant no test kills keeps its status, or, with ``--record-survivors``
and ``--only unchecked`` or ``both``, is written as survived (0): every listed test passed on it.
``--only survived`` takes mutmut's "no tests" mutants (33) too; ``--skip-recorded`` leaves out
those recorded in equivalent.md. Before each mutant the package's process-wide memos are emptied
(``rnmpc_verify.testing.caches``; ``--keep-memos`` keeps them): a memo the real code filled would
answer for the mutant, which then "survives" without having run. The module fixtures computed
once on the real code stay (so they must not depend on the mutated module).

    python tests/mutation/survivors.py --work /tmp/rnmpc-mutation/terrain \\
        --tests tests/unit/pathfollow/test_mutants_terrain.py [--only survived] [--dry-run]
"""

from __future__ import annotations

import argparse
import importlib.util
import inspect
import itertools
import json
import os
import shutil
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

FIXTURES = ("tmp_path", "monkeypatch")


class _Timeout(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Timeout()


def _call(fn: Any, kw: dict[str, Any], auto: list[Any], given: dict[str, Any] | None = None) -> None:
    """One test case with its autouse fixtures, the module's fixtures in ``given`` and the two
    built-in fixtures it may ask for."""
    import pytest

    need = [n for n in inspect.signature(fn).parameters if n not in kw]
    extra: dict[str, Any] = {n: given[n] for n in need if given and n in given}
    tmp = mp = None
    try:
        if "tmp_path" in need:
            tmp = extra["tmp_path"] = Path(tempfile.mkdtemp(prefix="mutsurv"))
        if "monkeypatch" in need:
            mp = extra["monkeypatch"] = pytest.MonkeyPatch()
        for f in auto:
            f()
        try:
            fn(**kw, **extra)
        except pytest.skip.Exception:
            pass
    finally:
        if mp is not None:
            mp.undo()
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _cases(fn: Any) -> list[dict[str, Any]]:
    """The keyword arguments of every parametrised case of a test function."""
    marks = [m for m in getattr(fn, "pytestmark", []) if m.name == "parametrize"]
    grids = []
    for m in marks:
        names = [n.strip() for n in m.args[0].split(",")] if isinstance(m.args[0], str) else list(m.args[0])
        rows = [v if len(names) > 1 else (v,) for v in m.args[1]]
        grids.append([dict(zip(names, r, strict=True)) for r in rows])
    return [{k: v for d in combo for k, v in d.items()} for combo in itertools.product(*grids)] or [{}]


def _load(path: Path) -> Any:
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = mod
    spec.loader.exec_module(mod)
    return mod


def _memo_clearer() -> Any:
    """``clear_caches`` of this tree's ``rnmpc_verify/testing/caches.py``, loaded by path: it acts
    on ``sys.modules``, so a work copy made before it existed is served as well."""
    path = Path(__file__).resolve().parents[2] / "rnmpc_verify" / "testing" / "caches.py"
    spec = importlib.util.spec_from_file_location("_mutation_memos", path)
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.clear_caches


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", type=Path, required=True, help="the group's copy (run.py's --work DIR/GROUP)")
    ap.add_argument("--tests", nargs="+", required=True, help="test modules, relative to the copy")
    ap.add_argument("--only", default="survived", choices=["survived", "unchecked", "both"])
    ap.add_argument("--match", nargs="+", default=[""], help="only mutants whose name contains one of these")
    ap.add_argument("-k", nargs="*", default=[], help="only tests named with one of these, in order")
    ap.add_argument("--dry-run", action="store_true", help="report, do not write mutmut's results")
    ap.add_argument(
        "--timeout", type=float, default=60.0, help="CPU seconds per mutant before it counts as a timeout"
    )
    ap.add_argument(
        "--record-survivors",
        action="store_true",
        help="with --only unchecked or both: write a mutant no listed test kills as survived (0)",
    )
    ap.add_argument(
        "--skip-recorded", action="store_true", help="leave out the mutants recorded in equivalent.md"
    )
    ap.add_argument(
        "--keep-memos",
        action="store_true",
        help="do not empty the package's memos before each mutant (faster; mutants inside memoised "
        "functions then survive unrun)",
    )
    a = ap.parse_args()
    mutants = (a.work / "mutants").resolve()
    os.chdir(mutants)
    sys.path[:0] = [str(mutants), *{str((mutants / t).parent) for t in a.tests}]
    from mutmut.mutation.trampoline import set_mutant_under_test

    metas = sorted(mutants.rglob("*.py.meta"))
    want = {"survived": (0, 33), "unchecked": (None,), "both": (0, 33, None)}[a.only]  # 33: no tests
    names: dict[str, Path] = {}
    for meta in metas:
        for k, v in json.loads(meta.read_text())["exit_code_by_key"].items():
            if v in want and any(m in k for m in a.match):
                names[k] = meta
    if a.skip_recorded:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from run import equivalent

        names = {k: v for k, v in names.items() if k not in equivalent()}
    set_mutant_under_test("")  # mutmut 3.8: "" is no mutant (None is refused)
    os.environ.pop("MUTANT_UNDER_TEST", None)
    tests = []
    for t in a.tests:
        mod = _load(mutants / t)
        marked = {
            k: f for k, f in vars(mod).items() if getattr(f, "_fixture_function_marker", None) is not None
        }
        auto = [  # pytest's fixture definitions: the function behind each autouse one
            f._get_wrapped_function() for f in marked.values() if f._fixture_function_marker.autouse
        ]
        own = {k: f for k, f in marked.items() if not f._fixture_function_marker.autouse}
        given = {k: f._get_wrapped_function()() for k, f in own.items()}  # the real code's, once
        for name, fn in vars(mod).items():
            if name.startswith("test_") and inspect.isfunction(fn):
                for kw in _cases(fn):
                    unknown = [
                        n
                        for n in inspect.signature(fn).parameters
                        if n not in kw and n not in FIXTURES and n not in given
                    ]
                    if unknown:
                        print(f"  left out (needs fixture {unknown[0]}): {t}::{name}")
                        continue
                    tests.append((f"{t}::{name}{kw or ''}", fn, kw, auto, given))
    if a.k:
        tests = [t for k in a.k for t in tests if k in t[0]]
    clean = []
    for test in tests:  # the real code: a test that fails there proves nothing about a mutant
        try:
            _call(test[1], test[2], test[3], test[4])
            clean.append(test)
        except Exception as e:  # noqa: BLE001
            print(f"  left out (fails on the real code, {type(e).__name__}): {test[0]}")
    tests = clean
    signal.signal(signal.SIGVTALRM, _alarm)  # CPU seconds of this process: a loaded machine is no timeout
    killed: dict[str, tuple[str, int]] = {}
    t0 = time.monotonic()
    clear = (lambda: 0) if a.keep_memos else _memo_clearer()
    for i, name in enumerate(sorted(names)):
        set_mutant_under_test(name)
        clear()
        signal.setitimer(signal.ITIMER_VIRTUAL, a.timeout)
        try:
            for tid, fn, kw, auto, given in tests:
                try:
                    _call(fn, kw, auto, given)
                except _Timeout:
                    raise
                except BaseException as e:  # noqa: BLE001 - any failure of a test kills the mutant
                    if isinstance(e, KeyboardInterrupt):
                        raise
                    killed[name] = (f"{tid}: {type(e).__name__}", 1)
                    break
        except _Timeout:
            killed[name] = ("timeout", 36)
        finally:
            signal.setitimer(signal.ITIMER_VIRTUAL, 0)
        what = killed.get(name, ("survived", 0))[0]
        print(f"[{i + 1}/{len(names)} {time.monotonic() - t0:.0f}s] {name}: {what}", flush=True)
        code = (
            killed[name][1]
            if name in killed
            else (0 if a.record_survivors and a.only in ("unchecked", "both") else None)
        )
        if code is not None and not a.dry_run:  # written at once: a run stopped early keeps its results
            data = json.loads(names[name].read_text())
            data["exit_code_by_key"][name] = code
            names[name].write_text(json.dumps(data, indent=4))
    set_mutant_under_test("")  # mutmut 3.8: "" is no mutant (None is refused)
    os.environ.pop("MUTANT_UNDER_TEST", None)
    print(f"killed {len(killed)} of {len(names)}")
    for n in sorted(set(names) - set(killed)):
        print(f"  not killed: {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
