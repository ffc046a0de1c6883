"""Hypothesis profiles: ``ci`` (fast, derandomized), ``dev`` (default), ``nightly`` (thorough).

Select with HYPOTHESIS_PROFILE=ci|dev|nightly; with CI set and no profile named, ``ci``.
"""

import os

from hypothesis import HealthCheck, settings

from rnmpc_verify.testing import load_every_module

# hypothesis draws some numbers from the constants of the project modules loaded so far: with
# all of them loaded first, a test's examples do not depend on the tests run before it
load_every_module()

settings.register_profile("ci", max_examples=25, derandomize=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", max_examples=50, deadline=None)
settings.register_profile("nightly", max_examples=1000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
# CI (CI=true) gets the fast derandomized profile unless one is named.
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci" if os.environ.get("CI") else "dev"))
