#!/usr/bin/env bash
# Reproduce every result we claim: runs the results campaigns (fixed seeds, resuming what
# runs/results/ already holds), then writes RESULTS.md and results/. A thin wrapper over
# `agrilogic results`; every option is passed on (--quick, --only ROW, --no-run, --list ...).
#   scripts/results.sh --quick            # 10 trials per row, under runs/results/quick
#   scripts/results.sh                    # the full run (hours on 2 cores; resumable)
#   scripts/results.sh --no-run           # regenerate RESULTS.md from the rows that finished
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL="${MUJOCO_GL:-egl}"
exec .venv/bin/agrilogic results "$@"
