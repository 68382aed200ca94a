"""Evaluation (the paper's Section 4): per-trial records -> metrics, attribution, report.

``trial`` (TrialRecord, the CSV table) and ``campaign_log`` (JSON Lines) give records;
``metrics``, ``measured`` (what a ``--no-execute`` run did not measure), ``breakdown``,
``attribution`` and ``sgg_recall`` (the admitted relations' recall) count over them;
``planner_split`` groups them by planner; ``tables``, ``report``, ``multi_report``, ``plots``
and ``html`` render; ``cli`` adds ``agrilogic report``. Campaigns: ``campaign``; one trial is
``trial_spec`` -> ``trial_observe`` -> ``trial_plan`` (+ ``screening``, ``trial_confidence``) ->
``trial_run`` (with ``trial_resources``); ``executors`` runs trials; ``campaign_cli``. See
docs/evaluation.md.
"""
