"""Run a group's surviving (or unchecked) mutants again in ONE process against chosen tests, and
record the kills in mutmut's results so that ``run.py GROUP --rescore`` scores them.

mutmut 3 forks a pytest run per mutant; on a loaded machine that is seconds of start-up and
collection per mutant. Its trampoline picks the mutant by name at every call
(``MUTANT_UNDER_TEST``), so one process can switch mutants between calls of the same test
functions: this script imports the tests from the group's scratch copy (``mutants/``), and for
each mutant calls each test (parametrised cases expanded from ``pytest.mark.parametrize``,
autouse fixtures of the module called first) and counts the mutant killed when one of them
raises. A kill is written as mutmut writes a failing pytest run (exit code 1); a mutant no test
kills keeps its status. Process-wide memo caches outside the mutated module are kept (they
hold the real code's answers of other modules, which no mutant of this module changes).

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
import sys
import time
from pathlib import Path
from typing import Any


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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", type=Path, required=True, help="the group's copy (run.py's --work DIR/GROUP)")
    ap.add_argument("--tests", nargs="+", required=True, help="test modules, relative to the copy")
    ap.add_argument("--only", default="survived", choices=["survived", "unchecked", "both"])
    ap.add_argument("--match", default="", help="only mutants whose name contains this")
    ap.add_argument("-k", nargs="*", default=[], help="only tests named with one of these, in order")
    ap.add_argument("--dry-run", action="store_true", help="report, do not write mutmut's results")
    a = ap.parse_args()
    mutants = (a.work / "mutants").resolve()
    os.chdir(mutants)
    sys.path[:0] = [str(mutants), *{str((mutants / t).parent) for t in a.tests}]
    from mutmut.mutation.trampoline import set_mutant_under_test

    metas = sorted(mutants.rglob("*.py.meta"))
    want = {"survived": (0,), "unchecked": (None,), "both": (0, None)}[a.only]
    names: dict[str, Path] = {}
    for meta in metas:
        for k, v in json.loads(meta.read_text())["exit_code_by_key"].items():
            if v in want and a.match in k:
                names[k] = meta
    set_mutant_under_test(None)
    os.environ.pop("MUTANT_UNDER_TEST", None)
    tests = []
    for t in a.tests:
        mod = _load(mutants / t)
        auto = [  # pytest's fixture definitions: the function behind each autouse one
            f._get_wrapped_function()
            for f in vars(mod).values()
            if getattr(getattr(f, "_fixture_function_marker", None), "autouse", False)
        ]
        for name, fn in vars(mod).items():
            if name.startswith("test_") and inspect.isfunction(fn):
                for kw in _cases(fn):
                    tests.append((f"{t}::{name}{kw or ''}", fn, kw, auto))
    if a.k:
        tests = [t for k in a.k for t in tests if k in t[0]]
    killed: dict[str, str] = {}
    t0 = time.monotonic()
    for i, name in enumerate(sorted(names)):
        set_mutant_under_test(name)
        for tid, fn, kw, auto in tests:
            try:
                for f in auto:
                    f()
                fn(**kw)
            except BaseException as e:  # noqa: BLE001 - any failure of a test kills the mutant
                if isinstance(e, KeyboardInterrupt):
                    raise
                killed[name] = f"{tid}: {type(e).__name__}"
                break
        what = killed.get(name, "survived")
        print(f"[{i + 1}/{len(names)} {time.monotonic() - t0:.0f}s] {name}: {what}", flush=True)
        if name in killed and not a.dry_run:  # written at once: a run stopped early keeps its kills
            data = json.loads(names[name].read_text())
            data["exit_code_by_key"][name] = 1
            names[name].write_text(json.dumps(data, indent=4))
    set_mutant_under_test(None)
    os.environ.pop("MUTANT_UNDER_TEST", None)
    print(f"killed {len(killed)} of {len(names)}")
    for n in sorted(set(names) - set(killed)):
        print(f"  not killed: {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
