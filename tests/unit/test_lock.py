"""The lock (constraints.txt) pins every dependency within pyproject's ranges; before a release, the newest
versions those ranges allow are tried against the golden answers (``-m slow``)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[2]
#: the packages whose digits decide certificates and trajectories: reported first in a finding
NUMERIC = ("numpy", "scipy", "sympy", "casadi", "cvxpy", "clarabel", "python-flint", "mpmath")


def _pins() -> dict[str, Version]:
    pins = {}
    for line in (ROOT / "constraints.txt").read_text("utf-8").splitlines():
        m = re.fullmatch(r"([A-Za-z0-9_.\-]+)==([^\s#;]+)\s*", line)
        if m:
            pins[canonicalize_name(m[1])] = Version(m[2])
    return pins


def _requirements() -> list[Requirement]:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["project"]
    return [Requirement(r) for r in (*meta["dependencies"], *meta["optional-dependencies"]["test"])]


def test_the_lock_pins_every_dependency_within_its_range():
    """A dependency added to pyproject.toml without regenerating the lock (the command in its header)
    would install unpinned on a fresh clone; a pin outside its range would not install at all."""
    pins = _pins()
    bad = []
    for req in _requirements():
        v = pins.get(canonicalize_name(req.name))
        if v is None or not req.specifier.contains(v, prereleases=True):
            bad.append(f"{req}: locked {v}")
    assert not bad, "regenerate constraints.txt (its header says how): " + "; ".join(bad)


def test_the_readme_and_ci_install_with_the_lock():
    """The README's two commands (its first two bash blocks) and every install of .ci/run."""
    blocks = (ROOT / "README.md").read_text("utf-8").split("```bash\n")[1:3]
    ci = (ROOT / ".ci" / "run").read_text("utf-8")
    installs = re.findall(r"pip install[^&\n]*", "".join(b.split("```")[0] for b in blocks) + ci)
    assert len(installs) == 4 and all("-c constraints.txt" in cmd for cmd in installs), installs


def _versions(python: Path) -> dict[str, str]:
    out = subprocess.run(
        [str(python), "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True, check=True
    ).stdout
    return {canonicalize_name(a): b for a, _, b in (ln.partition("==") for ln in out.splitlines()) if b}


@pytest.mark.slow
def test_newest_allowed_versions_give_the_golden_answers(tmp_path):
    """Release check: a fresh environment with the newest versions pyproject's ranges allow (no lock)
    runs the golden verdicts (tests/golden) and the closed-loop golden. A difference is a finding,
    reported with the versions that moved: either the answer is fragile (fix it) or the lock moves
    (regenerate constraints.txt and the goldens, saying why)."""
    venv = tmp_path / "newest"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k not in ("PIP_CONSTRAINT", "PYTHONPATH", "VIRTUAL_ENV")}
    inst = subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--upgrade", "-e", f"{ROOT}[test]"],
        capture_output=True,
        text=True,
        env=env,
        timeout=1800,
    )
    assert inst.returncode == 0, f"could not install the newest allowed versions: {inst.stderr[-2000:]}"
    pins, now = _pins(), _versions(py)
    moved = {n: (str(pins.get(n)), v) for n, v in now.items() if n in pins and str(pins[n]) != v}
    order = sorted(moved, key=lambda n: (n not in NUMERIC, n))
    run = subprocess.run(
        [
            str(py),
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-m",
            "",
            "tests/golden",
            "tests/unit/sim/test_loop_golden.py",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=env,
        timeout=3600,
    )
    failed = [ln for ln in run.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    assert run.returncode == 0, (
        "finding: under the newest allowed versions the golden answers differ\n"
        + "versions that moved from the lock: "
        + (", ".join(f"{n} {a} -> {b}" for n, (a, b) in ((n, moved[n]) for n in order)) or "none")
        + "\n"
        + "\n".join(failed or run.stdout.splitlines()[-30:])
    )
