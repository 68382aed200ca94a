#!/usr/bin/env bash
# The main job, end to end on the paper's Fig. 4 case (a ripe fruit occluded by a
# leaf): scene graph -> FACTs -> plans from each planner -> verification ->
# explanation -> motion feasibility -> the simulated loop, from the ground truth and from
# pixels (the shipped scene-graph model). Run scripts/setup.sh first.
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
    step $A plan "$SCENE" --planner llm --decoding choices
fi
if $A --help | grep -q " motion "; then
    step $A motion examples/reach_occluded_fruit.json examples/reach_occluded_fruit.plan.json
    step $A plan examples/reach_stem_blocked.json --planner asp --feasibility --tool-tilts none
    step $A motion examples/reach_stem_blocked.json examples/reach_stem_blocked.plan.json
fi
if $A --help | grep -q " sim "; then
    # The whole loop in the simulated greenhouse: observe, plan with the motion gate, execute.
    export MUJOCO_GL=${MUJOCO_GL:-egl}
    OUT=$(mktemp -d)
    step $A sim scene --seed 0 --scenario ripe_leaf_occluded --out "$OUT/bundle" --width 640 --height 360
    $A plan "$OUT/bundle/scene.json" --planner asp --k-rel 1000 --feasibility --json \
        | .venv/bin/python -c 'import json, sys; json.dump(json.load(sys.stdin)["plan"], sys.stdout)' > "$OUT/plan.json"
    step $A sim run "$OUT/bundle" "$OUT/plan.json"
    step $A sim view "$OUT/bundle" --out "$OUT/trial.gif"
    if .venv/bin/python -c "import torch, efficientnet_lite_pytorch" 2>/dev/null; then
        # The same loop from pixels: the shipped scene-graph model (sim-motifs) reads the image.
        step $A sgg predict "$OUT/bundle/rgb.png" --out "$OUT/predicted.json"
        step $A plan "$OUT/predicted.json" --planner asp
        $A plan "$OUT/predicted.json" --planner asp --json \
            | .venv/bin/python -c 'import json, sys; json.dump(json.load(sys.stdin)["plan"], sys.stdout)' \
            > "$OUT/plan_predicted.json"
        step $A sim run "$OUT/bundle" "$OUT/plan_predicted.json" --scene "$OUT/predicted.json"
    fi
fi
exit 0
