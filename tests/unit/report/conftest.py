"""One real :func:`gather` (checklist with a small budget, plus the RNMPC-vs-DVA comparison),
shared by every report test; ``cached_gather`` lets the CLI tests reuse it, so that the writer,
the renderers and the all-or-nothing replacement run for real without re-running the solvers."""

from __future__ import annotations

import dataclasses

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.report import build


@pytest.fixture(scope="session")
def results() -> build.Results:
    return build.gather(load_preset(), sim=True, budget_s=0.2, seeds=1)


@pytest.fixture()
def cached_gather(monkeypatch: pytest.MonkeyPatch, results: build.Results) -> list[dict]:
    """``gather`` returns the session's results (no solver re-run); records how it was called."""
    calls: list[dict] = []

    def fake(design, *, sim=True, budget_s=None, seeds=1, on_stage=build.no_stage, progress=None):  # noqa: ANN001, ANN202
        calls.append({"sim": sim, "budget_s": budget_s, "seeds": seeds})
        on_stage("checklist", None)
        on_stage("checklist", 0.0)
        if not sim:
            return dataclasses.replace(
                results,
                comparisons=(),
                seeds=(),
                world=None,
                options={"sim": False, "budget_s": budget_s, "seeds": 0},
            )
        return results

    monkeypatch.setattr(build, "gather", fake)
    return calls
