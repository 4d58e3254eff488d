"""The navigation-function certificate NF(kappa, delta) (DESIGN section 6, issue 14).

Import what you need from the submodules (this package imports none of them, so that the
checker can use :mod:`.compose`, :mod:`.record` and :mod:`.region` without loading the search)::

    from canav_verify.navigation.prover import prove_navigation       # -> NavigationResult
    from canav_verify.navigation.kappa import find_kappa              # -> KappaBracket
    from canav_verify.navigation.conditions import navigation_conditions
    from canav_verify.checker.navigation_replay import recheck_navigation   # arb; [] = verified
"""
