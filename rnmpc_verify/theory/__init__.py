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
assumption2     Phi inside X and X_{N-1}, kappa(Phi) inside U (Assumption 2, (14), (19))
common          parameter symbols, ``ReadingResult``
exact           exact design values (decimals, angles, legs) and the frame of Phi
condition       ``Condition`` / ``ForallCondition`` and ``ReadingContext`` (derived values once)
registry        the conditions in the order of the JSON contract
=============  =========================================================================

Each result module ends with its ``Condition`` (``CONDITION``; :mod:`.assumption2` has two):
id, title, equation, dependencies, the closed form or the for-all problems it poses, the design
keys a fix may vary, and a one-line summary of a result. :mod:`.registry` lists them; the
checklist, the console, the report and the re-check iterate it.
"""
