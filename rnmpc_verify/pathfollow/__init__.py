"""The path-following formulation of the RNMPC: follow each leg, not a point.

==============  ==========================================================================
module           content
==============  ==========================================================================
spec            the ``[formulation]`` section of a design file (schema and checks)
dynamics        (e, s, psi) error dynamics derived from :mod:`rnmpc_verify.model`
synthesis       terminal law, set and cost by SDP over the sector inclusion
certificates    the terminal claims on the nonlinear map as ForallProblems
legswitch       the switch between consecutive legs, as ForallProblems
condition       what every path-following condition provides (for-all, closed form)
conditions      the analogues of Theorems 1-3 and the leg switch, each a condition object
progress        the along-track speed floor and certified arrival times (its condition)
terrain         every leg's reach clear of the charted solid (its condition)
sensing         uncharted terrain seen in time (its condition)
registered      the list of the conditions in contract order, and the proof chain
repair          ``rnmpc-verify repair``: the nearest path-following design that holds
==============  ==========================================================================

Submodules are imported on use (the design loader needs only :mod:`.spec`). Every module but
:mod:`.repair` (which runs the checklist) is a statement: it imports no certificate engine and
no part of the kernel above its arithmetic (tests/unit/test_layers.py).
"""

__all__: list[str] = []
