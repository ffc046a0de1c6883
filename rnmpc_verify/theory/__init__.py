"""Symbolic derivations of every constant and condition of the paper, one module per result.

Each module derives its quantities from :mod:`rnmpc_verify.model` with sympy, evaluates them for a
design at the boundary (lambdified once) and returns frozen results with residuals (margins),
the numbers compared and the derivation (``latex()``). Two readings: ``literal`` (as printed) and
``structural`` (bounds derived from the model's structure).

=============  =========================================================================
module          result
=============  =========================================================================
property1       Lipschitz constant of f, Eq. (7): 1 + u_bar dt and the tight sup ||df/dx||
lemma1          prediction error (8) and the tightening radii of Remark 3 (both readings)
remark3         the tightened sets X_i are non-empty and passable
lemma2          c, L_c, L_v of Eqs. (15)-(16), mu from the workspace
eq20            kappa (19) and the terminal decrease (20), checked against the printed form
eq21            the gain conditions (21) at the worst pitch
theorem1        the set (22) and Theorem 1's claims at x+
eq23            the eps / eps_f interval (23) with (34) and Assumption 2; ``terminal_parameters``
eq33            the horizon bound (33)
theorem2        recursive feasibility (34)
theorem3        the ISS region (35)
common          parameter symbols, ``ReadingResult``
=============  =========================================================================
"""
