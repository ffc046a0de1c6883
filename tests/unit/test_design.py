"""Design loading: the preset, normalisation to SI/radians, and a table of malformed files."""

from __future__ import annotations

import math
import tomllib
from importlib import resources

import pytest

from rnmpc_verify import DesignError, design_from_dict, load_design, load_preset


def preset_dict() -> dict:
    text = resources.files("rnmpc_verify.presets").joinpath("tase2024.toml").read_text("utf-8")
    return tomllib.loads(text)


def test_preset_values_in_si_and_radians() -> None:
    d = load_preset()
    assert d.name == "tase2024"
    assert d.limits.surge_max == 20.0
    assert d.limits.pitch_max == pytest.approx(math.pi / 4)
    assert d.limits.pitch_rate_max == pytest.approx(math.radians(5.0))
    assert d.terminal.pitch_max == pytest.approx(math.pi / 4)
    assert d.sonar.half_swath == pytest.approx(math.radians(71.54))
    assert d.mpc.Q == ((0.06, 0, 0), (0, 0.06, 0), (0, 0, 0.06))
    assert d.mpc.horizon == 5
    # Derived quantities named in the paper (Sec. IV): gamma = w_bar dt = 2 m, 512 beams.
    assert d.gamma == 2.0
    assert d.beam_count == 512
    # Two quantities the paper calls R are distinct here.
    assert d.vehicle.collision_radius == 8.76 and d.sonar.range == 120.0


def test_default_is_preset_and_preset_name_accepted() -> None:
    assert load_design(None) == load_preset()
    assert load_design("tase2024") == load_preset()


def test_design_is_immutable() -> None:
    d = load_preset()
    with pytest.raises(AttributeError):
        d.mpc.dt = 2.0  # type: ignore[misc]


def test_replace_revalidates_and_keeps_original() -> None:
    d = load_preset()
    d2 = d.replace("mpc.dt", 0.5)
    assert d2.mpc.dt == 0.5 and d.mpc.dt == 1.0
    assert d2.gamma == 1.0
    with pytest.raises(DesignError, match=r"\[mpc\]\.dt"):
        d.replace("mpc.dt", -1.0)


def test_full_matrix_weights_accepted() -> None:
    data = preset_dict()
    data["mpc"]["Q"] = [[0.06, 0.01, 0.0], [0.01, 0.06, 0.0], [0.0, 0.0, 0.06]]
    d = design_from_dict(data)
    assert d.mpc.Q[0][1] == 0.01


def test_reference_pitches_follow_eq1() -> None:
    d = load_preset()
    th = d.mission.reference_pitches()
    # Leg 2 goes deeper (z 1300 -> 1350 over 500 m): nose down, negative pitch.
    assert th[1] == pytest.approx(-math.atan(50 / 500))
    assert th[2] == pytest.approx(-math.atan(-100 / 1700)) and th[2] > 0


def test_to_dict_is_json_ready() -> None:
    import json

    data = load_preset().to_dict()
    assert json.loads(json.dumps(data))["derived"]["beam_count"] == 512


def _set(path: str, value):
    def mutate(d: dict) -> None:
        *parents, leaf = path.split(".")
        node = d
        for p in parents:
            node = node[p]
        node[leaf] = value
    return mutate


def _delete(path: str):
    def mutate(d: dict) -> None:
        *parents, leaf = path.split(".")
        node = d
        for p in parents:
            node = node[p]
        del node[leaf]
    return mutate


NAN, INF = float("nan"), float("inf")

# (mutation, text that must appear in the message): every failure mode the issue lists.
MALFORMED = [
    pytest.param(_delete("mpc.dt"), r"\[mpc\]\.dt is required", id="missing-key"),
    pytest.param(_delete("sonar"), r"\[sonar\] is required", id="missing-section"),
    pytest.param(_delete("name"), r"name is required", id="missing-name"),
    pytest.param(_set("mpc.dt", "1.0"), r"\[mpc\]\.dt must be a number", id="string-for-number"),
    pytest.param(_set("mpc.dt", True), r"\[mpc\]\.dt must be a number", id="bool-for-number"),
    pytest.param(_set("mpc.horizon", 5.5), r"\[mpc\]\.horizon must be an integer", id="float-horizon"),
    pytest.param(_set("mpc.horizon", 0), r"\[mpc\]\.horizon must be an integer >= 1", id="zero-horizon"),
    pytest.param(_set("mpc.dt", 0.0), r"\[mpc\]\.dt must be > 0", id="zero-dt"),
    pytest.param(_set("mpc.dt", -1.0), r"\[mpc\]\.dt must be > 0", id="negative-dt"),
    pytest.param(_set("mpc.dt", NAN), r"\[mpc\]\.dt must be a finite number", id="nan-dt"),
    pytest.param(_set("limits.surge_max", INF), r"\[limits\]\.surge_max must be a finite", id="inf"),
    pytest.param(_set("limits.pitch_max_deg", 90.0), r"\[limits\]\.pitch_max_deg must lie in \(0, 90\)",
                 id="pitch-90"),
    pytest.param(_set("limits.pitch_max_deg", 0.0), r"\[limits\]\.pitch_max_deg", id="pitch-0"),
    pytest.param(_set("terminal.pitch_max_deg", 120.0), r"\[terminal\]\.pitch_max_deg", id="terminal-pitch"),
    pytest.param(_set("limits.surge_min", 25.0), r"\[limits\]\.surge_min must be <= \[limits\]\.surge_max",
                 id="surge-order"),
    pytest.param(_set("mpc.Q", [0.06, -0.01, 0.06]), r"\[mpc\]\.Q must be positive definite; eigenvalues",
                 id="Q-not-pd"),
    pytest.param(_set("mpc.R", [1e-4]), r"\[mpc\]\.R must be a diagonal list of 2 numbers or an 2x2",
                 id="R-shape"),
    pytest.param(_set("mpc.P", [[0.5, 0, 0], [0, 0.5], [0, 0, 0.5]]), r"\[mpc\]\.P\[1\] must have 3 entries",
                 id="P-ragged"),
    pytest.param(_set("mpc.P", [[0.5, 0.1, 0], [0, 0.5, 0], [0, 0, 0.5]]), r"\[mpc\]\.P must be symmetric",
                 id="P-asymmetric"),
    pytest.param(_set("mpc.Q", [0.06, NAN, 0.06]), r"\[mpc\]\.Q\[1\] must be finite", id="Q-nan"),
    pytest.param(_set("mpc.Q", [0.06, "a", 0.06]), r"\[mpc\]\.Q\[1\] must be a number", id="Q-string"),
    pytest.param(_set("mpc.dtt", 1.0), r"\[mpc\]\.dtt: unknown key .*did you mean 'dt'", id="typo-key"),
    pytest.param(_set("sonnar", {}), r"sonnar: unknown key .*did you mean 'sonar'", id="typo-section"),
    pytest.param(lambda d: d["mpc"].__setitem__("dtt", d["mpc"].pop("dt")),
                 r"\[mpc\]\.dtt: unknown key .*did you mean 'dt'", id="typo-reported-before-missing"),
    pytest.param(_set("mission.workspace", [[0.0, 0.0], [0.0, 10000.0]]),
                 r"\[mission\]\.workspace\[0\] must have x_min < x_max", id="empty-workspace"),
    pytest.param(_set("mission.start", [-5.0, 1300.0, 0.0]), r"\[mission\]\.start must lie inside",
                 id="start-outside"),
    pytest.param(_set("mission.waypoints", [[1600.0, 1300.0], [20000.0, 1300.0]]),
                 r"\[mission\]\.waypoints\[1\] must lie inside", id="waypoint-outside"),
    pytest.param(_set("mission.waypoints", [[1600.0, 1300.0], [1600.0, 1300.0]]),
                 r"\[mission\]\.waypoints\[1\] repeats waypoint 0", id="waypoint-repeat"),
    pytest.param(_set("mission.waypoints", []), r"\[mission\]\.waypoints must hold at least one",
                 id="no-waypoints"),
    pytest.param(_set("mission.waypoints", [[1600.0, 1300.0, 3.0]]), r"\[mission\]\.waypoints\[0\] must be \[x, z\]",
                 id="waypoint-shape"),
    pytest.param(_set("mission.waypoints", [[100.0, 1000.0]]), r"\[mission\]\.waypoints\[0\] makes a leg of pitch",
                 id="leg-too-steep"),
    pytest.param(_set("mission.waypoints", [[1600.0, 1300.0], [1500.0, 1300.0]]),
                 r"\[mission\]\.waypoints\[1\] must lie ahead", id="waypoint-behind"),
    pytest.param(_set("mission.start", [0.0, 1300.0, 60.0]), r"\[mission\]\.start\[2\]", id="start-pitch"),
    pytest.param(_set("mission.arrival_radius", 0.0), r"\[mission\]\.arrival_radius must be > 0", id="arrival"),
    pytest.param(_set("vehicle.collision_radius", -1.0), r"\[vehicle\]\.collision_radius must be > 0",
                 id="negative-radius"),
    pytest.param(_set("sonar.beam_step_deg", 0.0), r"\[sonar\]\.beam_step_deg must lie in", id="beam-step"),
    pytest.param(_set("sonar.range", -120.0), r"\[sonar\]\.range must be > 0", id="sonar-range"),
    pytest.param(_set("terminal.epsilon", -0.1), r"\[terminal\]\.epsilon must be > 0", id="epsilon"),
    pytest.param(_set("mpc", 3), r"\[mpc\] must be a table", id="section-not-table"),
    pytest.param(_set("disturbance.kind", "bangbang"), r"\[disturbance\]\.kind .*did you mean 'bang_bang'",
                 id="disturbance-kind"),
    pytest.param(_set("disturbance.kind", "sequence"), r"\[disturbance\]\.values must hold at least one",
                 id="empty-sequence"),
    pytest.param(_set("world.name", "moon"), r"\[world\]\.name must be one of", id="world-name"),
    pytest.param(_set("dva.gain", 0.0), r"\[dva\]\.gain must be > 0", id="dva-gain"),
    pytest.param(_set("limits.heave_max", -2.0), r"\[limits\]\.heave_max must be >= 0", id="heave"),
]


@pytest.mark.parametrize(("mutate", "message"), MALFORMED)
def test_malformed_design_raises_naming_the_key(mutate, message) -> None:
    data = preset_dict()
    mutate(data)
    with pytest.raises(DesignError, match=message) as info:
        design_from_dict(data)
    assert isinstance(info.value, ValueError)


def test_at_least_25_malformed_cases() -> None:
    assert len(MALFORMED) >= 25


def test_bad_files(tmp_path) -> None:
    with pytest.raises(DesignError, match="does not exist"):
        load_design(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = \n")
    with pytest.raises(DesignError, match="not valid TOML"):
        load_design(bad)
    with pytest.raises(DesignError, match="is a directory"):
        load_design(tmp_path)
    with pytest.raises(DesignError, match="unknown preset 'tase2025'.*did you mean 'tase2024'"):
        load_preset("tase2025")


@pytest.mark.parametrize(
    "body",
    [
        "a = " + "[" * 50_000 + "]" * 50_000,  # Python's stack ran out in the TOML parser (exit 3)
        "a = " + "{b = " * 20_000 + "1" + "}" * 20_000,
        "a = " + "[" * 300 + "]" * 300,  # parses, but deeper than any design
    ],
    ids=["array-50000", "table-20000", "array-300"],
)
def test_a_file_nested_too_deep_is_refused_by_name(tmp_path, body: str) -> None:
    """Regression: a design file nested thousands deep raised RecursionError inside tomllib, an
    internal error (exit 3); it is a design error (exit 2) naming the file and the limit."""
    from rnmpc_verify.design import MAX_DESIGN_DEPTH

    f = tmp_path / "deep.toml"
    f.write_text(body + "\n", "utf-8")
    refused = rf"deep\.toml: tables or arrays nested deeper than {MAX_DESIGN_DEPTH}"
    with pytest.raises(DesignError, match=refused):
        load_design(f)


def test_a_byte_order_mark_is_read_as_the_same_design(tmp_path) -> None:
    """A file an editor saved with a UTF-8 byte-order mark is the same design (tomllib refused it
    as 'Invalid statement (at line 1, column 1)')."""
    text = resources.files("rnmpc_verify.presets").joinpath("tase2024.toml").read_text("utf-8")
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    assert load_design(f).raw == load_preset().raw


@pytest.mark.parametrize("key", ["heave_max", "horizon"])
def test_an_integer_past_pythons_digit_limit_is_a_design_error(tmp_path, key: str) -> None:
    """Regression: a 5000-digit integer made tomllib raise ValueError (Python's 4300-digit limit
    on int conversion), an internal error (exit 3)."""
    import re

    text = resources.files("rnmpc_verify.presets").joinpath("tase2024.toml").read_text("utf-8")
    f = tmp_path / "big.toml"
    f.write_text(re.sub(rf"({key}\s*=\s*)[^\n#]+", r"\g<1>" + "9" * 5000, text, count=1), "utf-8")
    with pytest.raises(DesignError, match=r"big\.toml: a number has more than \d+ digits, more than can be read"):
        load_design(f)
