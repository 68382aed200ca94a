#!/usr/bin/env bash
# The main job, end to end on the paper's Fig. 4 case (a ripe fruit occluded by a
# leaf): scene graph -> FACTs -> plans from each planner -> verification ->
# explanation -> motion feasibility. Run scripts/setup.sh first.
set -uo pipefail
cd "$(dirname "$0")/.."
A=.venv/bin/agrilogic
SCENE=${1:-examples/fig4_leaf_occlusion.json}
step() { printf '\n\033[1m$ %s\033[0m\n' "$*"; "$@"; echo "(exit $?)"; }

step $A facts "$SCENE" --format text
step $A plan "$SCENE" --planner rules
step $A plan "$SCENE" --planner asp --alternatives 2
step $A check "$SCENE" examples/fig4_hallucinated.plan.json
step $A explain "$SCENE" examples/fig4_hallucinated.plan.json --minimal --fix
step $A why "$SCENE" --task prune --target 2
if $A plan --help | grep -q -- "--decoding"; then
    step $A plan "$SCENE" --planner llm --decoding facts
fi
if $A --help | grep -q " motion "; then
    step $A motion examples/reach_occluded_fruit.json examples/reach_occluded_fruit.plan.json
fi
exit 0
