"""Closed-loop verification at scale: many runs over random scenarios on ``dask.distributed``,
STL robustness per run (``rtamt``), Parquet rows, violation bounds, CMA-ES falsification.

Modules: :mod:`.specs` (STL specifications), :mod:`.scenario` (the scenario distribution),
:mod:`.rows` (one run -> one row), :mod:`.store` (the campaign directory), :mod:`.runner` (Dask),
:mod:`.stats` (Clopper-Pearson and the scenario approach), :mod:`.falsify`, :mod:`.report`
(the report section), :mod:`.cli` (the ``campaign`` command and ``simulate --from``).
"""

from .falsify import FalsifyResult, falsify
from .rows import run_row
from .runner import CampaignPlan, CampaignRun, connect, execute, plan_campaign
from .scenario import DISTRIBUTION, Scenario, draw_scenario
from .specs import SPEC_NAMES, evaluate_specs, specifications
from .stats import SpecStatistics, campaign_statistics, clopper_pearson_upper, scenario_epsilon
from .store import load_meta, load_rows

__all__ = [
    "FalsifyResult",
    "falsify",
    "run_row",
    "CampaignPlan",
    "CampaignRun",
    "connect",
    "execute",
    "plan_campaign",
    "DISTRIBUTION",
    "Scenario",
    "draw_scenario",
    "SPEC_NAMES",
    "evaluate_specs",
    "specifications",
    "SpecStatistics",
    "campaign_statistics",
    "clopper_pearson_upper",
    "scenario_epsilon",
    "load_meta",
    "load_rows",
]
