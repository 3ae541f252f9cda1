#!/usr/bin/env bash
# Table 6.1 at reduced scale (docs/table-6-1.md). With no variables set it trains and scores the published
# table's rows: Additive at 1e-3 and 1e-4; the relational model at 1e-3, 1e-4 and 1e-3 with the cosine schedule,
# each without the free-motion rule (none), with it in training too (always) and with it when predicting (predict);
# batch 20, 50 epochs of 8,000 windows, all on one reduced data set (200 training trials, the seed's: 1000; 100
# test trials; 8,000 windows an epoch, the seed's: all ~1.7M). Then the epoch-50 checkpoints are scored against
# the baselines and the oracle on 20,000 test windows and 8,192 rollout starts (with 512 the 1-frame means of the
# best models and of constant velocity, about 1 mm, were within sampling noise of each other), into
# OUT/table.md and OUT/evaluation.json. Two trainings at a time, one torch thread each; about 15 minutes on an
# otherwise idle 2-core machine. Re-running skips trained rows.
#
# ROWS chooses the rows: words KIND:LR[:SCHEDULE[:FREE_MOTION]] (SCHEDULE constant or cosine; FREE_MOTION none,
# predict or always, relational only), e.g. ROWS="relational:1.0e-4 additive:1.0e-3:cosine". A row's run is
# OUT/KIND[_FREE_MOTION][_SCHEDULE]_lrLR (e.g. relational_predict_cosine_lr1.0e-3). KINDS and LRS instead give
# the grid of every kind at every rate (e.g. KINDS="additive direct" LRS="1.0e-4 1.0e-5"), at SCHEDULE.
# SETS adds --set options to every training and TAG is appended to their kind in the run names.
# OUT, TRAIN_TRIALS, TEST_TRIALS, EPOCH_SAMPLES and EPOCHS scale it (EPOCH_SAMPLES=0 TRAIN_TRIALS=1000
# TEST_TRIALS=200: the dissertation's full protocol); EVALUATE=0 skips the scoring.
# Write learning rates as 1.0e-4: YAML 1.1 reads a bare 1e-4 as a string.
set -euo pipefail
OUT=${OUT:-runs/table_6_1}
TRAIN_TRIALS=${TRAIN_TRIALS:-200}
TEST_TRIALS=${TEST_TRIALS:-100}
EPOCH_SAMPLES=${EPOCH_SAMPLES:-8000}
EPOCHS=${EPOCHS:-50}
SCHEDULE=${SCHEDULE:-constant}
EVALUATE=${EVALUATE:-1}
TAG=${TAG:-}
read -r -a SETS <<< "${SETS:-}"
PUBLISHED="additive:1.0e-3 additive:1.0e-4"
for rule in none predict always; do  # the published order
  PUBLISHED="$PUBLISHED relational:1.0e-3::$rule relational:1.0e-4::$rule relational:1.0e-3:cosine:$rule"
done
if [ -n "${KINDS:-}${LRS:-}" ]; then
  ROWS=""
  for kind in ${KINDS:-additive direct relational}; do
    for lr in ${LRS:-1.0e-3 1.0e-4 1.0e-5}; do ROWS="$ROWS $kind:$lr:$SCHEDULE"; done
  done
fi
ROWS=${ROWS:-$PUBLISHED}

run_name() {  # kind lr schedule free_motion
  local name="$1$TAG"
  [ -z "$4" ] || [ "$4" = none ] || name="${name}_$4"
  [ "$3" = constant ] || name="${name}_$3"
  echo "${name}_lr$2"
}

train() {  # kind lr schedule free_motion
  local name extra=()
  name=$(run_name "$@")
  for option in "${SETS[@]}"; do extra+=(--set "$option"); done
  [ -z "$4" ] || extra+=(--set "model.relational.free_motion=$4")
  [ -f "$OUT/$name/checkpoints/epoch_$(printf %04d "$EPOCHS").pt" ] && return 0
  physlearn predictor pretrain --config configs/predictor.yaml --no-progress \
    --set run_dir="$OUT/$name" --set train_data="$OUT/train" --set test_data="$OUT/test" \
    --set model.kind="$1" --set lr="$2" --set lr_schedule="$3" --set epochs="$EPOCHS" \
    --set epoch_samples="$EPOCH_SAMPLES" --set test_samples=5000 --set threads=1 "${extra[@]}" > "$OUT/$name.log" 2>&1
}

mkdir -p "$OUT"
[ -f "$OUT/train/manifest.json" ] || physlearn data generate --config configs/data/train.yaml --out "$OUT/train" --set trials="$TRAIN_TRIALS" --no-progress
[ -f "$OUT/test/manifest.json" ] || physlearn data generate --config configs/data/test.yaml --out "$OUT/test" --set trials="$TEST_TRIALS" --no-progress
physlearn data inspect "$OUT/train"
running=0
checkpoints=()
for row in $ROWS; do
  IFS=: read -r kind lr schedule rule <<< "$row"
  schedule=${schedule:-constant}
  checkpoints+=("$OUT/$(run_name "$kind" "$lr" "$schedule" "$rule")/checkpoints/epoch_$(printf %04d "$EPOCHS").pt")
  train "$kind" "$lr" "$schedule" "$rule" &
  running=$((running + 1))
  if [ "$running" -ge 2 ]; then wait -n; running=$((running - 1)); fi
done
wait
[ "$EVALUATE" = 1 ] || exit 0
physlearn predictor evaluate "${checkpoints[@]}" --data "$OUT/test" --samples 20000 --rollouts 8192 \
  --json "$OUT/evaluation.json" | tee "$OUT/table.md"
