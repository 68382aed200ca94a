"""Interventional replay of a campaign: what the decision would have been with other FACTs.

In: the logged records of a campaign (their scene graphs, admitted FACTs and decisions). Out: one
row per replayed trial (the oracle replay on ground-truth FACTs, the counterfactual replay of each
cooperation flip with the suspected FACT edits undone), their summary and its Markdown. No
simulation and no perception runs; the same planners and verifier re-plan.
"""
