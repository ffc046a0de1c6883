"""The nightly recheck fuzz as a script that prints its figures (never a timed test).

Mutated honest check documents (the strategy of ``tests/unit/kernel/test_fuzz.py``: one to three
mutations of the preset's document at random places) are re-checked by the kernel, in chunks of
hypothesis examples with one seed each, so a run stopped by ``--minutes`` still reports what it
did. Printed and written to ``--out`` (JSON): the number of documents, the exit-code histogram
(0, 1, 2; an internal error counts as 3 and a document still running after ``--guard`` seconds of
CPU as "hang", each with its mutation and the document saved beside ``--out``), and the largest wall and
CPU time one document took, with the load average.

The property (0, 1 or 2 only, never 3, no hang) is the nightly test
``test_recheck_fuzz_nightly``; this script is the same fuzz with figures:

    nice -n 19 python benchmarks/fuzz_recheck.py --n 10000 --out fuzz.json
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "unit" / "kernel"))

from _measure import load_average  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=10_000, help="documents to re-check")
    ap.add_argument("--chunk", type=int, default=250, help="documents per hypothesis run (one seed each)")
    ap.add_argument("--minutes", type=float, default=None, help="stop after this long (a partial count)")
    ap.add_argument("--guard", type=float, default=120.0, help="hang guard per document [s of CPU]")
    ap.add_argument(
        "--first-chunk",
        type=int,
        default=0,
        help="seed of the first chunk: a run that goes on from one stopped after K chunks starts at K, "
        "so the two runs together re-check distinct documents (chunk k is hypothesis seed k)",
    )
    ap.add_argument("--out", type=Path, default=Path("fuzz_recheck.json"))
    a = ap.parse_args()

    import warnings

    from hypothesis import HealthCheck, Phase, given, seed, settings
    from hypothesis import strategies as st
    from test_fuzz import _exit_code, mutated
    from test_hostile_documents import hang_guard

    from rnmpc_verify.certify.checklist import run_checklist
    from rnmpc_verify.design import load_preset

    warnings.filterwarnings("ignore", message="Generating overly large repr")
    honest = json.loads(json.dumps(run_checklist(load_preset()).to_json(), allow_nan=False))
    counts: collections.Counter = collections.Counter()
    worst = {"wall_s": 0.0, "cpu_s": 0.0, "mutation": ""}
    findings: list[dict[str, Any]] = []
    t_start = time.monotonic()
    slow = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture]

    def _run(doc: Any) -> tuple[int | str, str]:
        try:
            # CPU time, not wall time: at nice 19 on a loaded machine a document that needs 0.7 s
            # of CPU took 60 s of wall time and was reported as a hang (it re-checks in 0.97 s)
            with hang_guard(a.guard, cpu=True):
                return _exit_code(doc), ""
        except AssertionError as e:  # the guard: a hang
            return "hang", str(e)
        except Exception as e:  # an internal error: what the CLI reports as exit 3
            return 3, f"{type(e).__name__}: {str(e)[:300]}"

    def one(data: st.DataObject) -> None:
        if sum(counts.values()) >= a.n:
            return
        doc, what = data.draw(mutated(honest), label="mutation")
        w0, c0 = time.perf_counter(), time.process_time()
        rc, why = _run(doc)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        counts[rc] += 1
        if wall > worst["wall_s"]:
            worst.update(wall_s=wall, cpu_s=cpu, mutation=what)
        worst["cpu_s_max"] = max(worst.get("cpu_s_max", 0.0), cpu)
        if rc not in (0, 1, 2):
            path = a.out.with_name(f"{a.out.stem}_finding{len(findings)}.json")
            path.write_text(json.dumps(doc, default=str))
            findings.append({"exit": rc, "why": why, "mutation": what, "document": str(path)})

    chunk = a.first_chunk
    while sum(counts.values()) < a.n:
        if a.minutes is not None and time.monotonic() - t_start > 60 * a.minutes:
            break
        run = settings(
            max_examples=a.chunk,
            deadline=None,
            database=None,
            suppress_health_check=slow,
            phases=(Phase.generate,),  # a figure-printing run: an error is reported, not shrunk
        )(given(data=st.data())(one))
        seed(chunk)(run)()
        chunk += 1
        _write(a.out, counts, worst, findings, t_start, chunk)
    res = _write(a.out, counts, worst, findings, t_start, chunk)
    print(json.dumps(res, indent=1))
    return 0 if set(counts) <= {0, 1, 2} and res["documents"] >= a.n else 1


def _write(out: Path, counts, worst, findings, t_start: float, chunks: int) -> dict:  # noqa: ANN001
    n = sum(counts.values())
    wall = time.monotonic() - t_start
    res = {
        "documents": n,
        "exit_codes": {str(k): v for k, v in sorted(counts.items(), key=lambda kv: str(kv[0]))},
        "max_wall_s_per_document": round(worst["wall_s"], 3),
        "max_cpu_s_per_document": round(worst.get("cpu_s_max", 0.0), 3),
        "slowest_mutation": worst["mutation"],
        "findings": findings,
        "chunks": chunks,  # the next chunk's seed: chunks first_chunk..chunks-1 were run
        "wall_s": round(wall, 1),
        "documents_per_wall_minute": round(60 * n / wall, 1) if wall else None,
        "machine": load_average(),
    }
    out.write_text(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    sys.exit(main())
