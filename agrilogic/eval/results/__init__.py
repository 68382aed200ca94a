"""``agrilogic results``: every results row's campaign (resumed), then RESULTS.md.

In: the rows of the results page (a planner label under a perception setting) and the campaign
folders they produce. Out: each row's report, replay and provenance collected as a
:class:`~agrilogic.eval.results.collect.RowResult`, rendered as RESULTS.md with one summary SVG.
"""
