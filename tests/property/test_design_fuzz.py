"""Random mutations of the preset never give anything but a valid Design or a DesignError."""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources

from hypothesis import given
from hypothesis import strategies as st

from rnmpc_verify import Design, DesignError, design_from_dict, load_design

PRESET = tomllib.loads(
    resources.files("rnmpc_verify.presets").joinpath("tase2024.toml").read_text("utf-8"))


def _paths(node: dict, prefix: tuple = ()) -> list[tuple]:
    out = []
    for k, v in node.items():
        out.append(prefix + (k,))
        if isinstance(v, dict):
            out.extend(_paths(v, prefix + (k,)))
    return out


PATHS = _paths(PRESET)

junk = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, 1e300, -1e-300]),
    st.text(max_size=8),
    st.lists(st.floats(allow_nan=True), max_size=4),
    st.lists(st.lists(st.floats(-1e4, 1e4), max_size=4), max_size=4),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=3),
)

mutation = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(PATHS), junk),
    st.tuples(st.just("delete"), st.sampled_from(PATHS), st.none()),
    st.tuples(st.just("add"), st.sampled_from(PATHS), junk),
    st.tuples(st.just("scale"), st.sampled_from(PATHS), st.floats(-3, 3)),
)


def _apply(data: dict, op: str, path: tuple, value) -> None:
    node = data
    for p in path[:-1]:
        node = node.get(p) if isinstance(node, dict) else None
        if not isinstance(node, dict):
            return
    leaf = path[-1]
    if op == "set":
        node[leaf] = value
    elif op == "delete":
        node.pop(leaf, None)
    elif op == "add":
        node[leaf + "_x"] = value
    elif op == "scale" and isinstance(node.get(leaf), float):
        node[leaf] = node[leaf] * value


@given(st.lists(mutation, min_size=1, max_size=4))
def test_mutated_preset_is_valid_or_design_error(mutations) -> None:
    """Property: any mutation of the preset yields a Design or a DesignError, never another error."""
    data = copy.deepcopy(PRESET)
    for op, path, value in mutations:
        _apply(data, op, path, value)
    try:
        d = design_from_dict(data)
    except DesignError as exc:
        assert str(exc)
        return
    assert isinstance(d, Design)
    assert d.mpc.dt > 0 and d.mpc.horizon >= 1 and 0 < d.limits.pitch_max < math.pi / 2


@given(st.text(max_size=200))
def test_random_toml_text(tmp_path_factory, text) -> None:
    """Property: arbitrary file contents give a Design or a DesignError."""
    path = tmp_path_factory.mktemp("fuzz") / "d.toml"
    path.write_text(text, encoding="utf-8")
    try:
        load_design(path)
    except DesignError:
        pass
