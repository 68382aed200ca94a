"""The report of a run: tables, plots, terminal summary and one self-contained HTML page.

In: trial records (one planner's, or a multi-planner run split by planner) and the metric values
computed over them. Out: the :class:`~agrilogic.eval.report.tables.Report` value, rendered once
as Markdown, JSON, PNG plots and HTML (written atomically), and the lines ``agrilogic report``
(:mod:`agrilogic.eval.report.cli`) prints.
"""
