"""Typed documents: committed JSON Schemas match the models; one serializer; schema CLI."""

from __future__ import annotations

import io
import json
import math
from fractions import Fraction

import pytest

from rnmpc_verify.cli import main
from rnmpc_verify.documents import KINDS, DocumentError, model_for, schema_path, schema_text
from rnmpc_verify.documents.serial import canonical_json, sha256_of, to_jsonable
from rnmpc_verify.documents.check import SCHEMA_VERSION


def _present() -> list[str]:
    out = []
    for k in KINDS:
        try:
            model_for(k)
        except DocumentError:
            continue
        out.append(k)
    return out


@pytest.mark.parametrize("kind", _present())
def test_committed_schema_matches_model(kind: str) -> None:
    """Regenerate with: rnmpc-verify schema KIND > rnmpc_verify/schemas/KIND.schema.json"""
    assert schema_path(kind).read_text(encoding="utf-8") == schema_text(kind)
    schema = json.loads(schema_text(kind))
    assert "schema_version" in schema["properties"]


@pytest.mark.parametrize("kind", ["design", "check"])
def test_schema_cli_prints_the_schema(kind: str) -> None:
    out = io.StringIO()
    assert main(["schema", kind], out=out, err=io.StringIO()) == 0
    assert out.getvalue() == schema_text(kind)


def test_schema_of_a_missing_model_is_exit_2_in_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib

    real = importlib.import_module

    def fake(name: str, *a: object) -> object:
        if name == "rnmpc_verify.documents.report":
            raise ModuleNotFoundError(name=name)
        return real(name, *a)

    monkeypatch.setattr(importlib, "import_module", fake)
    err = io.StringIO()
    assert main(["schema", "report"], out=io.StringIO(), err=err) == 2
    assert err.getvalue().count("\n") == 1 and "not present yet" in err.getvalue()


def test_check_document_validates_and_binds_its_design(honest: dict) -> None:
    from rnmpc_verify.documents.check import CheckDocument

    m = CheckDocument.model_validate(honest)
    assert m.schema_version == SCHEMA_VERSION and m.design_sha256 == sha256_of(honest["design_file"])


def test_serializer_non_finite_and_exact_numbers() -> None:
    assert to_jsonable({"a": (1, math.inf, -math.inf, math.nan, Fraction(1, 4))}) == \
        {"a": [1, "inf", "-inf", "nan", 0.25]}
    assert canonical_json({"b": 1, "a": [1.5]}) == '{"a":[1.5],"b":1}'
