"""Clopper-Pearson and scenario-approach bounds against known values; what the statistics count."""

import math

import pytest

from rnmpc_verify.campaign.stats import campaign_statistics, clopper_pearson_upper, scenario_epsilon


@pytest.mark.parametrize("n", [1, 10, 59, 200, 3000])
def test_zero_violations_closed_form(n):
    """k = 0: P(Bin(n, p) = 0) = (1 - p)^n = beta  ->  p = 1 - beta^(1/n) (Clopper & Pearson 1934)."""
    assert clopper_pearson_upper(0, n, 0.95) == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-12)
    assert scenario_epsilon(0, n, 0.05) == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-9)


def test_known_table_values():
    # one-sided 95 % upper limits (binomial tail solved exactly): k=1,n=10 -> 0.3942; k=2,n=20 -> 0.2826;
    # the "rule of three" for n = 100: 0.0295
    assert clopper_pearson_upper(1, 10, 0.95) == pytest.approx(0.39416, abs=5e-5)
    assert clopper_pearson_upper(2, 20, 0.95) == pytest.approx(0.28262, abs=5e-5)
    assert clopper_pearson_upper(0, 100, 0.95) == pytest.approx(0.02951, abs=5e-5)
    assert clopper_pearson_upper(5, 5, 0.95) == 1.0


@pytest.mark.parametrize("k,n", [(0, 7), (1, 10), (3, 50), (17, 200)])
def test_scenario_epsilon_is_the_binomial_tail(k, n):
    from scipy.stats import binom

    eps = scenario_epsilon(k, n, 0.05)
    assert binom.cdf(k, n, eps) == pytest.approx(0.05, abs=1e-9)
    assert eps == pytest.approx(clopper_pearson_upper(k, n, 0.95), rel=1e-7)


def test_bad_arguments():
    for k, n in [(-1, 5), (6, 5), (0, 0)]:
        with pytest.raises(ValueError):
            clopper_pearson_upper(k, n)
    with pytest.raises(ValueError):
        clopper_pearson_upper(0, 5, 1.0)


def _row(i, rob, source="random", ctrl="rnmpc"):
    return {"row": i, "controller": ctrl, "source": source, "rob_clearance": rob}


def test_statistics_count_errors_as_violations_and_drop_falsifier_rows():
    rows = [_row(0, 1.0), _row(1, -0.5), _row(2, math.nan), _row(3, 2.0), _row(4, -9.0, "falsify")]
    (st,) = campaign_statistics(rows, ["clearance"], "test distribution")
    assert (st.n, st.violations, st.no_answer) == (4, 2, 1)
    assert st.worst_robustness == -0.5 and st.worst_row == 1
    assert st.cp_upper == pytest.approx(clopper_pearson_upper(2, 4))
    assert "N = 4" in st.statement and "k = 2" in st.statement and st.distribution == "test distribution"


def test_not_exercised_runs_make_no_claim():
    rows = [_row(0, math.inf), _row(1, math.inf)]
    (st,) = campaign_statistics(rows, ["clearance"], "d")
    assert st.n == 0 and st.not_exercised == 2 and math.isnan(st.cp_upper)
    assert "no claim" in st.statement
