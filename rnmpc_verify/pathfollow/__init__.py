"""Path-following formulation of the RNMPC (issue 11)."""
