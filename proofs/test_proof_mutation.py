"""Premise mutations turn the affected obligations red (and only those): the obligations have
teeth. Each mutation changes one premise of the preset."""

from __future__ import annotations

import pytest

from rnmpc_verify import load_preset
from rnmpc_verify.obligations import HELD, run_proofs

MUTATIONS = [
    # theta_T of (22) at pi/3: cos(pi/3) dt k1 no longer outweighs the weights in (21)
    ("terminal.pitch_max_deg", 60.0, {"theorem1.eq21_first"}),
    # P != I/2: the printed (20) is wrong and {V <= eps_f} leaves Phi
    ("mpc.P", [0.6, 0.5, 0.5], {"theorem1.eq20", "theorem1.terminal_in_phi"}),
    # k1 > 0: the cross term's factor -k1 dt is negative and (21)'s cos term positive
    ("terminal.k1", 1.0, {"theorem1.eq21_first", "theorem1.cross_term"}),
    # k2 > 0: (21)'s second condition
    ("terminal.k2", 1.0, {"theorem1.eq21_second"}),
]


@pytest.mark.parametrize("key,value,turn_red", MUTATIONS, ids=[m[0] for m in MUTATIONS])
def test_mutation_turns_exactly_the_affected_steps_red(preset_run, key, value, turn_red) -> None:  # noqa: ANN001
    before = {r.id: r.status for r in preset_run.results}
    after = {r.id: r.status for r in run_proofs(load_preset().replace(key, value)).results}
    red = {k for k in before if before[k] == HELD and after[k] != HELD}
    assert red == turn_red
    assert all(after[k] == "fails" for k in turn_red)
