"""The path-following formulation of the RNMPC: follow each leg, not a point.

==============  ==========================================================================
module           content
==============  ==========================================================================
spec            the ``[formulation]`` section of a design file (schema and checks)
dynamics        (e, s, psi) error dynamics derived from :mod:`rnmpc_verify.model`
synthesis       terminal law, set and cost by SDP over the sector inclusion
certificates    the terminal claims on the nonlinear map as ForallProblems
legswitch       the switch between consecutive legs, as ForallProblems
conditions      the formulation's conditions (analogues of Theorems 1-3), ReadingResults
registered      their registry entries (``formulation = "path_following"``)
repair          ``rnmpc-verify repair``: the nearest path-following design that holds
==============  ==========================================================================

Submodules are imported on use (the design loader needs only :mod:`.spec`).
"""

__all__: list[str] = []
