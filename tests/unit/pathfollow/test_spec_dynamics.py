"""[formulation] parsing and the leg-frame error dynamics derived from the model."""

from __future__ import annotations

import pytest
import sympy as sp

from rnmpc_verify import load_preset, model
from rnmpc_verify.design import design_from_dict
from rnmpc_verify.errors import DesignError
from rnmpc_verify.pathfollow import dynamics as dyn


def _with(section: dict) -> dict:
    raw = load_preset().raw
    raw["formulation"] = section
    return raw


def test_preset_is_paper_and_its_document_is_unchanged() -> None:
    d = load_preset()
    assert d.formulation.kind == "paper" and not d.formulation.path_following
    assert "formulation" not in d.to_dict()


def test_path_following_keys_in_si() -> None:
    d = design_from_dict(_with({"kind": "path_following", "cruise_speed": 18.0, "gain": [0.01, -0.6],
                                "terminal_set": [0.01, 50.0], "corridor": 20.0, "sector_deg": 10.0}))
    f = d.formulation
    assert f.path_following and f.cruise_speed == 18.0 and f.gain == (0.01, -0.6)
    assert f.terminal_set == ((0.01, 0.0), (0.0, 50.0)) and f.corridor == 20.0
    assert f.sector == pytest.approx(0.17453292519943295)
    assert d.to_dict()["formulation"]["kind"] == "path_following"


@pytest.mark.parametrize(("section", "needle"), [
    ({"kind": "path_folowing"}, "did you mean 'path_following'"),
    ({"kind": "paper", "cruise_speed": 10.0}, 'applies only to kind = "path_following"'),
    ({"kind": "path_following", "cruise_speed": 25.0}, "[formulation].cruise_speed"),
    ({"kind": "path_following", "cruise_speed": float("nan")}, "[formulation].cruise_speed"),
    ({"kind": "path_following", "gain": [1.0]}, "[formulation].gain"),
    ({"kind": "path_following", "terminal_set": [[1.0, 2.0], [2.0, 1.0]]}, "positive definite"),
    ({"kind": "path_following", "terminal_cost": [[1.0, 0.5], [0.4, 1.0]]}, "symmetric"),
    ({"kind": "path_following", "terminal_set": [1.0, True]}, "[formulation].terminal_set"),
    ({"kind": "path_following", "corridor": -1.0}, "[formulation].corridor"),
    ({"kind": "path_following", "sector_deg": 50.0}, "[formulation].sector_deg"),
    ({"kind": "path_following", "cruise": 1.0}, "unknown key"),
])
def test_bad_sections_name_the_key(section: dict, needle: str) -> None:
    with pytest.raises(DesignError) as exc:
        design_from_dict(_with(section))
    assert needle in str(exc.value)


def test_hand_derivation_matches_the_model() -> None:
    """Issue 11's e_dot = -u sin psi + w cos psi, s_dot = u cos psi + w sin psi, psi_dot = q."""
    assert dyn.hand_derivation_residual() == sp.zeros(3, 1)


def test_euler_form_is_the_model_step() -> None:
    u, q, w, dt = (*model.U_SYM, model.W_SYM, model.DT_SYM)
    want = sp.Matrix([dyn.E + dt * (-u * sp.sin(dyn.PSI) + w * sp.cos(dyn.PSI)),
                      dyn.S + dt * (u * sp.cos(dyn.PSI) + w * sp.sin(dyn.PSI)), dyn.PSI + dt * q])
    assert (dyn.euler_error() - want).applyfunc(sp.simplify) == sp.zeros(3, 1)


def test_prediction_error_does_not_depend_on_the_state() -> None:
    """The structural tightening: the heave's effect on a step is (w cos psi, w sin psi, 0) dt."""
    g = dyn.prediction_error_growth()
    assert not g.has(dyn.E) and not g.has(dyn.S) and g[2] == 0
    assert sp.simplify(g[0] ** 2 + g[1] ** 2 - (model.W_SYM * model.DT_SYM) ** 2) == 0


def test_switch_map_is_a_rotation() -> None:
    delta = sp.Symbol("delta", real=True)
    m = dyn.switch_map(delta)
    assert sp.simplify(m[0] ** 2 + m[1] ** 2 - dyn.E**2 - dyn.S**2) == 0
    assert m[2] == dyn.PSI - delta
