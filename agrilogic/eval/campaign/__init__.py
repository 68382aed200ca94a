"""A closed-loop evaluation campaign: N trials x planners, resumable, into one JSON Lines log.

In: a :class:`~agrilogic.eval.campaign.runner.Campaign` (the trial mix, the planners, the trial
configuration) and an executor (this process, worker processes or Ray). Out:
``RUN_DIR/trials.jsonl`` (one record per trial and planner), ``campaign.json`` and the per-planner
logs; ``agrilogic campaign`` (:mod:`agrilogic.eval.campaign.cli`) also runs sensitivity sweeps and
replays.
"""
