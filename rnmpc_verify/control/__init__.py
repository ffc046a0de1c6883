"""Controllers: the RNMPC of Eq. (9) and the DVA baseline of Eqs. (37)-(41)."""
