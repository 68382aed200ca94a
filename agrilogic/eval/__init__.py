"""Evaluation (the paper's Section 4): per-trial records -> metrics, attribution, report.

``trial`` (TrialRecord, the CSV table) and ``campaign_log`` (JSON Lines) give records;
``metrics``, ``breakdown`` and ``attribution`` count over them; ``tables``, ``report``,
``plots`` and ``html`` render; ``cli`` adds ``agrilogic report``. See docs/evaluation.md.
"""
