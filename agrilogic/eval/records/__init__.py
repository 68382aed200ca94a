"""The per-trial records: one evaluated trial as a checked value, and the two ways to read a campaign.

In: a campaign's JSON Lines log (``RUN_DIR/trials.jsonl``, checked against
``agrilogic/schemas/trial.schema.json``) or a plain per-trial CSV table. Out: a tuple of frozen
:class:`~agrilogic.eval.records.record.TrialRecord` values, the one input of every metric. The
campaign's log writer lives here too, so the campaign and the replays append records the same way.
"""
