"""The agreement table the what-if scripts of issue #12 print (sgg_tau_whatif.py,
sgg_occluded_whatif.py): one row per planner and variant."""

from __future__ import annotations

KEYS = ("decision", "task", "target", "cooperation")

#: (planner label, variant) -> [(reference task, agreement flags per key)]
Rows = dict[tuple[str, str], list[tuple[str, dict[str, bool]]]]


def print_agreement(rows: Rows, column: str) -> None:
    """Agreement with the reference per planner and variant (``column`` names the variant),
    and the decision agreement per reference task."""
    print(f"| planner | N | {column} | decision | task | target | cooperation | decision by reference task |")
    print("|---|---|---|---|---|---|---|---|")
    for (label, variant), rs in rows.items():
        cells = " | ".join(f"{sum(a[k] for _, a in rs) / len(rs):.2f}" for k in KEYS)
        tasks = sorted({t for t, _ in rs})
        by = ", ".join(f"{t} {sum(a['decision'] for tt, a in rs if tt == t)}/{sum(tt == t for tt, _ in rs)}"
                       for t in tasks)
        print(f"| {label} | {len(rs)} | {variant} | {cells} | {by} |")
