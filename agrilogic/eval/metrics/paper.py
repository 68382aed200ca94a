"""The paper's published Section 4 numbers, transcribed with the table and row each came from.

Data only; :mod:`agrilogic.eval.report.versus` sets a run beside them. ``printed`` is the value
exactly as printed (where no counts are printed, its decimals set the rounding a match is
judged at); ``unit`` is
``rate`` (0-1), ``percent``, ``s``, ``count`` or ``p``; ``numerator``/``denominator``
are given where the paper prints them. ``key`` names the quantity in
:func:`agrilogic.eval.report.versus.resolve`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Unit = Literal["rate", "percent", "s", "count", "p"]


@dataclass(frozen=True)
class Published:
    key: str
    label: str
    printed: str
    unit: Unit
    source: str
    numerator: int | None = None
    denominator: int | None = None


def _t5(key: str, label: str, printed: str, num: int, den: int, row: str) -> Published:
    return Published(key, label, f"{printed} ({num}/{den})", "rate", f"Table 5, row '{row}' (also Table 7)", num, den)


PUBLISHED: tuple[Published, ...] = (
    # -- Section 4.3: the ground-truth mix -------------------------------------------------
    Published("mix:harvest", "Harvesting trials (H)", "11", "count", "Section 4.3, paragraph 1"),
    Published("mix:prune", "Leaf-removal/pruning trials (P)", "14", "count", "Section 4.3, paragraph 1"),
    Published("mix:thin", "Thinning trials (T)", "25", "count", "Section 4.3, paragraph 1"),
    Published("mix:coop", "Trials requiring cooperation (CC = True)", "14", "count", "Section 4.3, paragraph 1"),
    # -- Table 5 (rates and counts; Table 7 repeats the validity rows) -----------------------
    _t5("psr", "PSR", "0.90", 45, 50, "PSR (Precondition satisfaction rate)"),
    _t5("fne", "FnE", "0.82", 41, 50, "FnE (Feasibility and executability)"),
    _t5("cas", "CAS", "0.90", 45, 50, "CAS (Correct action sequence)"),
    _t5("v_plan", "V_plan", "0.82", 41, 50, "V_plan (PSR ∧ FnE ∧ CAS)"),
    _t5("v_strict", "V_strict", "0.78", 39, 50, "V_strict (V_plan ∧ ¬HR)"),
    Published("da", "DA (full tuple)", "0.58 (29/50)", "rate", "Table 5, row 'DA (Full tuple agreement)'", 29, 50),
    Published("tpa", "TPA", "0.90 (45/50)", "rate", "Table 5, row 'TPA (Task-planning agreement)'", 45, 50),
    Published("cda", "CDA", "0.82 (41/50)", "rate", "Table 5, row 'CDA (Cooperation decision agreement)'", 41, 50),
    Published("tsa", "TSA", "0.82 (41/50)", "rate", "Table 5, row 'TSA (Target selection agreement)'", 41, 50),
    _t5("hr", "HR", "0.16", 8, 50, "HR (Hallucination rate)"),
    Published("asr", "ASR", "0.60 (30/50)", "rate", "Table 5, row 'ASR (Action success rate)'", 30, 50),
    Published("time_coop", "Execution time, cooperative", "9.8", "s", "Table 5, row 'Time' (9.8/15.2 s)"),
    Published("time_noncoop", "Execution time, non-cooperative", "15.2", "s", "Table 5, row 'Time' (9.8/15.2 s)"),
    Published("ss", "Successful-and-safe", "0.56 (28/50)", "rate", "Table 5, row 'Successful-and-safe execution rate'",
              28, 50),
    Published("uepr", "UEPR", "1.00 (12/12)", "rate", "Table 5, row 'UEPR'; Section 4.8", 12, 12),
    Published("uepr_paper", "UEPR, the paper's reading (aborts for an invalid logical plan)", "1.00 (12/12)", "rate",
              "Table 5, row 'UEPR'; Section 4.8 (its own count: the 12 aborts of Table 11, row 3)", 12, 12),
    # -- Table 8 (percent per reference task) ---------------------------------------------
    *(Published(f"table8:{task}:{col}", f"{name} {label}", printed, "percent", f"Table 8, row '{name}'")
      for task, name, values in (
          ("harvest", "Harvesting", ("90.9", "81.8", "90.9", "18.2", "81.8", "81.8")),
          ("prune", "Leaf-removal/pruning", ("85.7", "85.7", "92.9", "0.0", "78.6", "71.4")),
          ("thin", "Thinning", ("92.0", "80.0", "72.0", "24.0", "40.0", "36.0")),
          ("overall", "Overall", ("90.0", "82.0", "82.0", "16.0", "60.0", "56.0")))
      for (col, label), printed in zip(
          (("tpa", "TPA"), ("cda", "CDA"), ("tsa", "TSA"), ("hr", "HR"), ("asr", "ASR"), ("ss", "Successful+safe")),
          values, strict=True)),
    Published("table8:harvest:n", "Harvesting N", "11", "count", "Table 8, row 'Harvesting'"),
    Published("table8:prune:n", "Leaf-removal/pruning N", "14", "count", "Table 8, row 'Leaf-removal/pruning'"),
    Published("table8:thin:n", "Thinning N", "25", "count", "Table 8, row 'Thinning'"),
    # -- Table 9 and Section 4.7 ----------------------------------------------------------
    Published("table9:agreement", "Cooperation agreement", "41", "count", "Table 9, row 'Agreement'"),
    Published("table9:missed:n", "Missed cooperation (MC)", "6", "count", "Table 9, row 'MC'"),
    Published("table9:missed:missing_fact", "MC from a missing occluded FACT", "4", "count", "Table 9, row 'MC'"),
    Published("table9:missed:reasoning", "MC from hallucinated reasoning", "2", "count", "Table 9, row 'MC'"),
    Published("table9:unnecessary:n", "Unnecessary cooperation (UCM)", "3", "count", "Table 9, row 'UCM'"),
    Published("table9:unnecessary:false_fact", "UCM from a false occluded FACT", "3", "count",
              "Table 9, row 'UCM'"),
    Published("table9:unnecessary:reasoning", "UCM from hallucinated reasoning", "0", "count",
              "Table 9, row 'UCM'"),
    Published("table9:all:n", "All cooperation flips", "9", "count", "Table 9, row 'All cooperation flips'"),
    Published("flips:perception", "Flips from relational FACTs", "77.8% (7/9)", "percent", "Section 4.7, paragraph 1",
              7, 9),
    Published("flips:hallucinated", "Flips in hallucinated plans", "2/8", "rate", "Section 4.7, paragraph 1", 2, 8),
    Published("flips:grounded", "Flips in grounded plans", "7/42", "rate", "Section 4.7, paragraph 1", 7, 42),
    Published("fisher:p", "Fisher's exact test, flips vs HR (p)", "0.62", "p", "Section 4.7, paragraph 1"),
    Published("flips:oracle", "Cooperation agreement bound with correct FACTs", "0.96 (48/50)", "rate",
              "Section 4.7, paragraph 2; Section 5.1", 48, 50),
    Published("flips:task:thin", "Flips in thinning", "5/25", "rate", "Section 4.7, paragraph 2", 5, 25),
    Published("flips:task:harvest", "Flips in harvesting", "2/11", "rate", "Section 4.7, paragraph 2", 2, 11),
    Published("flips:task:prune", "Flips in leaf-removal/pruning", "2/14", "rate", "Section 4.7, paragraph 2",
              2, 14),
    # -- Table 10 ---------------------------------------------------------------------------
    Published("table10:same", "Trials with the rule baseline's action", "38/50", "rate",
              "Table 10, 'Trials with same action', row 'Decision accuracy (TPA/CDA/TSA)'", 38, 50),
    Published("table10:same_exec", "Same action: execution outcome", "0.81", "rate",
              "Table 10, 'Trials with same action', row 'Execution outcome (ASR/successful-and-safe)'"),
    Published("table10:different", "Trials with a different action", "12/50", "rate",
              "Table 10, 'Trials with different action', row 'Decision accuracy'", 12, 50),
    Published("table10:different_valid", "Different action: logically valid", "0.92", "rate",
              "Table 10, 'Trials with different action', row 'Logical validity' (valid alternative decisions)"),
    # -- Table 11 ---------------------------------------------------------------------------
    Published("table11:successful_safe", "Successful and safe execution", "28", "count", "Table 11, row 1"),
    Published("table11:successful_risk", "Successful, but safety risk detected", "2", "count", "Table 11, row 2"),
    Published("table11:aborted_invalid_plan", "Aborted due to invalid logical plan", "12", "count",
              "Table 11, row 3; Section 4.8"),
    Published("table11:aborted_infeasible", "Aborted due to physical infeasibility", "8", "count",
              "Table 11, row 4; Section 4.8"),
    # -- Table 13 (percent); the last four come out over V_plan, see docs/evaluation.md ------
    *(Published(key, label, printed, "percent", f"Table 13, column '{label}'")
      for key, label, printed in (
          ("psr", "PSR", "90.0"), ("fne", "FnE", "82.0"), ("cas", "CAS", "90.0"), ("v_plan", "V_plan", "82.0"),
          ("v_strict", "V_strict", "78.0"), ("da", "DA", "58.0"), ("vf_da_plan", "VF-DA", "61.0"),
          ("asr", "ASR", "60.0"), ("vec_plan", "VEC", "65.9"), ("ari_plan", "ARI", "29.6"),
          ("p_ve_plan", "P(v ∧ e)", "54.0"))),
)
