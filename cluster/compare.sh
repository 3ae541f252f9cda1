#!/usr/bin/env bash
# The comparison (`physlearn experiment compare`, configs/compare.yaml) on the Ray cluster launcher's cluster
# (cluster/ray-cluster.yaml), its units spread over the worker nodes as Ray tasks of 1 CPU, UNITS at a time, and the
# results copied back to runs/cluster/NAME/ on this machine. Run from the repository root with the same Ray as the
# recipe's pin (`pip install "ray[default]==2.61.0"`) and cloud credentials for `ray up`:
#   bash cluster/compare.sh                          # 10 worlds x 3 seeds x 7 methods, 48 units at a time
#   UNITS=64 SETS="worlds=20 seeds=5" bash cluster/compare.sh          # larger: any key of the comparison
# The driver runs on the head (no CPUs for tasks) and writes run_dir on the head's disk (STORAGE); re-running the
# script resumes the same run (finished stages and units are kept). `ray down` deletes the head's disk: this script
# rsyncs the run down first and leaves the cluster up (take it down with `ray down -y cluster/ray-cluster.yaml`).
set -euo pipefail
CLUSTER=${CLUSTER:-cluster/ray-cluster.yaml}
STORAGE=${STORAGE:-/home/ubuntu/physlearn-runs}
NAME=${NAME:-compare}
UNITS=${UNITS:-48}
SETS=${SETS:-}
PORT=${PORT:-8265}
# what the job's working dir leaves out, and how long `ray job stop` waits for the stages in flight to save (3 s default)
EXCLUDES='{"excludes": ["/.venv", "/runs", "/data", "/checkpoints", "/build", "/dist", ".git", "*.pt", "*.mp4"],
  "env_vars": {"RAY_JOB_STOP_WAIT_TIME_S": "60"}}'
extra=()
for option in $SETS; do extra+=(--set "$option"); done

ray up -y "$CLUSTER"
ray dashboard -p "$PORT" "$CLUSTER" &        # forwards the head's dashboard, where jobs are submitted
dashboard=$!
trap 'kill "$dashboard"' EXIT
until curl -sf "http://127.0.0.1:$PORT/api/version" > /dev/null; do sleep 2; done
ray job submit --address "http://127.0.0.1:$PORT" --working-dir . --runtime-env-json "$EXCLUDES" \
    -- python -m physlearn experiment compare --config compare --no-progress \
    --set parallel_units="$UNITS" --set run_dir="$STORAGE/runs/$NAME" "${extra[@]}"
mkdir -p "runs/cluster/$NAME"
ray rsync-down "$CLUSTER" "$STORAGE/runs/$NAME/" "runs/cluster/$NAME/"
echo "report: runs/cluster/$NAME/report.md"
