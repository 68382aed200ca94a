"""One closed-loop trial (Section 4.1): observe -> perceive -> FACTs -> plan -> verify/repair -> screen -> execute.

In: a :class:`~agrilogic.eval.trial.spec.TrialSpec` (seed, reference task) and the planner and
trial configuration. Out: one record per planner, a typed
:class:`~agrilogic.eval.records.trial_json.TrialJson` (built by :mod:`agrilogic.eval.trial.record_build`) in the
shape of ``agrilogic/schemas/trial.schema.json`` (what the campaign log holds and
:mod:`agrilogic.eval.records` reads back).
"""
