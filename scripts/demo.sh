#!/usr/bin/env bash
# The main job, end to end on the paper's Fig. 4 case (a ripe fruit occluded by a leaf):
# scene graph -> FACTs -> plans from each planner -> verification -> explanation -> motion
# feasibility -> the simulated loop, from the ground truth and from pixels (the shipped
# scene-graph model). Run scripts/setup.sh first.
#
# Each step says in one sentence what it shows and which exit code it should end with (some
# steps are meant to fail: a rejected plan is the verifier doing its job). The script exits 1
# when any step's exit code differs from the expected one, 0 otherwise.
# Its files go to runs/demo (override: DEMO_OUT=DIR), nothing outside the checkout.
set -uo pipefail
cd "$(dirname "$0")/.."
A=${AGRILOGIC:-.venv/bin/agrilogic}
PY=${PYTHON:-.venv/bin/python}
SCENE=${1:-examples/fig4_leaf_occlusion.json}
OUT=${DEMO_OUT:-runs/demo}
mkdir -p "$OUT"
STEPS=0
WRONG=()

# step EXPECTED_EXIT "what it shows" COMMAND...
step() {
    local want=$1 what=$2
    shift 2
    STEPS=$((STEPS + 1))
    local note=""
    [ "$want" -ne 0 ] && note=" (expected to fail: exit $want)"
    printf '\n\033[1m[%d] %s%s\033[0m\n$ %s\n' "$STEPS" "$what" "$note" "$*"
    "$@"
    local rc=$?
    if [ "$rc" -eq "$want" ]; then
        echo "(exit $rc, as expected)"
    else
        echo "(exit $rc, EXPECTED $want)"
        WRONG+=("[$STEPS] $* -> exit $rc, expected $want")
    fi
}

# compare GT_SCENE GT_PLAN SEEN_SCENE SEEN_PLAN: one line, whether the plan made from pixels reached the
# decision made on the ground truth (task, target, cooperation)
compare() {
    "$PY" - "$@" <<'PY'
import json, sys
from pathlib import Path


def load(path):
    return json.loads(Path(path).read_text()) if Path(path).is_file() else None


def iou(a, b):
    w = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    h = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - w * h
    return w * h / union if union > 0 else 0.0


def said(task, target, coop):
    return f"{task} target {target}, cooperation {'yes' if coop else 'no'}"


gt_scene, gt_plan, seen_scene, seen_plan = (load(p) for p in sys.argv[1:5])
if gt_plan is None or seen_plan is None or gt_scene is None or seen_scene is None:
    print("from pixels: cannot compare the decisions (a plan or a scene is missing)")
    sys.exit(0)
target = seen_plan.get("target_id")
if target is not None:
    box = next((o["bbox"] for o in seen_scene["objects"] if o["id"] == target), None)
    best = max(((iou(box, o["bbox"]), o["id"]) for o in gt_scene["objects"]), default=(0.0, None)) if box else (0, None)
    target = best[1] if best[0] >= 0.5 else f"{target} (no ground-truth object under its box)"
truth = said(gt_plan["task"], gt_plan.get("target_id"), gt_plan["cooperation"])
seen = said(seen_plan["task"], target, seen_plan["cooperation"])
if truth == seen:
    print(f"from pixels: reached the ground truth's decision ({truth})")
else:
    print(f"from pixels: did NOT reach the ground truth's decision: {seen} from the image, {truth} from the ground truth")
PY
}

# plan_json SCENE OUT_FILE PLANNER_ARGS...: write the plan of `plan --json` (exit code of `plan`)
plan_json() {
    local scene=$1 out=$2
    shift 2
    $A plan "$scene" "$@" --json > "$out.full"
    local rc=$?
    "$PY" -c 'import json, sys; json.dump(json.load(open(sys.argv[1]))["plan"], open(sys.argv[2], "w"))' \
        "$out.full" "$out" 2>/dev/null || rm -f "$out"
    return $rc
}

step 0 "The scene graph becomes the closed FACT set every planner reads (one line per object and predicate)." \
    $A facts "$SCENE" --format text
step 0 "The rule planner (Algorithm 1 as a clingo program) pushes the occluding leaf, then approaches the fruit." \
    $A plan "$SCENE" --planner rules
step 0 "The solver planner finds the same decision by optimisation and shows the next-best ones it rejected." \
    $A plan "$SCENE" --planner asp --alternatives 2
step 1 "A hallucinated plan (it cites object 9, which does not exist) is rejected by the verifier, rule by rule." \
    $A check "$SCENE" examples/fig4_hallucinated.plan.json
step 1 "The explanation of that rejection: a smallest set of conflicting claims and the nearest valid plan." \
    $A explain "$SCENE" examples/fig4_hallucinated.plan.json --minimal --fix
step 0 "Why the planners do not prune leaf 2 here: the rule or preference that rules the decision out." \
    $A why "$SCENE" --task prune --target 2
if $A plan --help | grep -q -- "--decoding"; then
    step 0 "The language-model planner (embedded Gemma 3 270M) chooses among verified decisions only." \
        $A plan "$SCENE" --planner llm --decoding choices
fi
if $A --help | grep -q " motion "; then
    step 0 "Motion screening: IK, collision and paths for every primitive of a plan, before anything moves." \
        $A motion examples/reach_occluded_fruit.json examples/reach_occluded_fruit.plan.json
    step 1 "With the paper's fixed tool orientation a stem blocks the approach, so no feasible plan exists." \
        $A plan examples/reach_stem_blocked.json --planner asp --feasibility --tool-tilts none
    step 0 "With tilted tools (the default) the same plan is feasible: the arm reaches around the stem." \
        $A motion examples/reach_stem_blocked.json examples/reach_stem_blocked.plan.json
fi
if $A --help | grep -q " sim "; then
    export MUJOCO_GL=${MUJOCO_GL:-egl}
    step 0 "The simulated greenhouse renders a seeded canopy with its ground-truth scene graph and label." \
        $A sim scene --seed 2 --scenario ripe_leaf_occluded --out "$OUT/bundle" --width 640 --height 360
    step 0 "The solver planner with the motion gate plans on the ground-truth graph (the plan goes to a file)." \
        plan_json "$OUT/bundle/scene.json" "$OUT/plan.json" --planner asp --feasibility
    step 0 "The robot executes that plan in MuJoCo: push the leaf, then approach the fruit." \
        $A sim run "$OUT/bundle" "$OUT/plan.json"
    step 0 "An animation of the trial." $A sim view "$OUT/bundle" --out "$OUT/trial.gif"
    if "$PY" -c "import torch, efficientnet_lite_pytorch" 2>/dev/null; then
        step 0 "From pixels: the shipped scene-graph model (sim-motifs) reads the rendered image." \
            $A sgg predict "$OUT/bundle/rgb.png" --out "$OUT/predicted.json"
        step 0 "The solver planner plans on the predicted graph (the plan goes to a file)." \
            plan_json "$OUT/predicted.json" "$OUT/plan_predicted.json" --planner asp
        # seed 2: the same decision as on the ground truth, but the predicted leaf's box puts the push's
        # pre-contact pose out of the left arm's reach (ik_unreachable), so the gate aborts the trial
        step 1 "The robot is given the plan made from pixels: the motion gate aborts it before anything moves (the push on the predicted leaf is out of the left arm's reach)." \
            $A sim run "$OUT/bundle" "$OUT/plan_predicted.json" --scene "$OUT/predicted.json"
        # the two decisions side by side: planned on the ground-truth graph and on the predicted one, the
        # predicted target matched to the ground-truth object it shows (box IoU >= 0.5, as a campaign does)
        compare "$OUT/bundle/scene.json" "$OUT/plan.json" "$OUT/predicted.json" "$OUT/plan_predicted.json"
    fi
fi

echo
if [ ${#WRONG[@]} -eq 0 ]; then
    echo "demo: all $STEPS steps ended with the expected exit code (files in $OUT)"
    exit 0
fi
echo "demo: ${#WRONG[@]} of $STEPS steps ended with an unexpected exit code:"
printf '  %s\n' "${WRONG[@]}"
exit 1
