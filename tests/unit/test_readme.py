"""The README's two commands stay true: CI runs the README's test command verbatim."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    blocks = text.split("```bash\n")[1:3]
    return [b.split("\n```")[0].strip() for b in blocks]


def test_ci_runs_the_readme_test_command() -> None:
    main_job, tests = _readme_commands()
    ci_lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert tests in ci_lines
    assert "pytest" in tests and "rnmpc-verify report" in main_job


def _bench_readme():  # noqa: ANN202
    import importlib.util
    import sys

    bench = ROOT / "benchmarks"
    sys.path.insert(0, str(bench))  # its _measure helper
    try:
        spec = importlib.util.spec_from_file_location("bench_readme", bench / "bench_readme.py")
        mod = importlib.util.module_from_spec(spec)
        sys.modules["bench_readme"] = mod  # its dataclasses look their module up
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(bench))
    return mod


def test_the_readme_timings_are_the_benchmarks_table_and_say_their_load() -> None:
    """The README's timing table is the one benchmarks/bench_readme.py writes: every row names a
    workload of the benchmark, its load figures, and "quiet" only where both are below the
    threshold; the main command's sentence points to the table, not to a bare figure."""
    import re

    bench = _bench_readme()
    text = (ROOT / "README.md").read_text()
    assert bench.BEGIN in text and bench.END in text
    rows = bench._old_rows(text)
    assert rows, "the README's timing table has no rows"
    known = {w.what for w in bench.WORKLOADS}
    assert set(rows) <= known, set(rows) - known
    assert next(w.what for w in bench.WORKLOADS if w.name == "report") in rows  # the main job is timed
    for line in rows.values():
        load = line.strip().strip("|").split("|")[3].strip()
        m = re.fullmatch(r"(quiet|loaded): ([\d.]+) before, ([\d.]+) others during, \d+ cores", load)
        assert m, load
        quiet = float(m[2]) < bench.QUIET_LOAD and float(m[3]) < bench.QUIET_LOAD
        assert (m[1] == "quiet") == quiet, line
    main_job = text.split("```bash\n")[0].strip().rsplit("\n\n", 1)[-1]
    assert "(#timings)" in main_job and "about 10 s" not in main_job


def test_the_benchmark_keeps_rows_it_did_not_rerun(tmp_path) -> None:  # noqa: ANN001
    bench = _bench_readme()
    what = {w.name: w.what for w in bench.WORKLOADS}
    row = bench.Row("check", what["check"], 61.0, 18.0, 0.2, 0.1, 1, "2026-01-01", 2)
    readme = tmp_path / "README.md"
    readme.write_text(f"head\n{bench.BEGIN}\n{bench.END}\ntail\n")
    bench.write_readme([row], readme)
    first = readme.read_text()
    assert "| 1 min 1 s | 18.0 s | quiet: 0.20 before, 0.10 others during, 2 cores | 1 |" in first
    loaded = bench.Row("prove", what["prove"], 9.0, 3.0, 2.5, 0.1, 1, "2026-01-02", 2)
    bench.write_readme([loaded], readme)
    second = readme.read_text()
    assert "quiet: 0.20 before" in second and "loaded: 2.50 before" in second
    assert second.startswith("head\n") and second.endswith("tail\n")
