"""The public API lives in rnmpc_verify.__all__, and every name in it exists."""

import rnmpc_verify


def test_all_names_exist_and_are_unique() -> None:
    names = rnmpc_verify.__all__
    assert len(names) == len(set(names))
    for name in names:
        assert hasattr(rnmpc_verify, name), name


def test_core_names_exported() -> None:
    for name in ("Design", "load_design", "load_preset", "DesignError", "RnmpcError", "model"):
        assert name in rnmpc_verify.__all__
