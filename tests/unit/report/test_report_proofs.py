"""The report's proof section is the run of `rnmpc-verify prove`, in report.json, Markdown and HTML."""

import json

from rnmpc_verify import load_preset
from rnmpc_verify.documents.report import ReportDocument
from rnmpc_verify.obligations import run_proofs
from rnmpc_verify.report.writer import write_report


def test_proof_section_is_the_prove_run(tmp_path):
    design = load_preset()
    write_report(design, tmp_path / "r", sim=False, budget_s=0.2)
    doc = json.loads((tmp_path / "r" / "report.json").read_text())
    ReportDocument.model_validate(doc)
    run = run_proofs(design)
    assert doc["proofs"] == json.loads(json.dumps(run.to_dict()))
    assert not run.holds and run.failing  # the preset's proofs do not all hold
    md = (tmp_path / "r" / "report.md").read_text()
    page = (tmp_path / "r" / "report.html").read_text()
    assert "## Proofs, step by step" in md and 'id="proofs"' in page
    for step in run.failing:
        assert f"| {step} |" in md and f"<code>{step}</code>" in page
