"""The clingo runtime: which ``.lp`` files are in force and how they are loaded, checked, grounded,
bounded and logged.

- :mod:`~agrilogic.solver.rule_sources`, :mod:`~agrilogic.solver.ruleset`: the packaged ``asp/`` folder and
  the user's ``--rules`` files, loaded once into a :class:`~agrilogic.solver.ruleset.RuleSet`
- :mod:`~agrilogic.solver.rule_parse`, :mod:`~agrilogic.solver.rules_text`, :mod:`~agrilogic.solver.check_docs`:
  reading rule files and checking that every check has its comment
- :mod:`~agrilogic.solver.consts`: ``-c NAME=VALUE`` against the rules' ``#const`` statements
- :mod:`~agrilogic.solver.vocabulary`: the ontology's words as ASP facts
- :mod:`~agrilogic.solver.grounding`, :mod:`~agrilogic.solver.solve_bound`, :mod:`~agrilogic.solver.clingo_log`:
  grounding errors, the solve-time bound and clingo's messages
"""
