#!/usr/bin/env bash
# Table 6.1 at reduced scale (README, "Table 6.1, reproduced at reduced scale"): every model kind
# (Additive, Direct, relational) at each learning rate, checkpoints at 10-50 epochs, batch 20,
# scored against the baselines and the oracle on a held-out test set.
# Reduced: 200 training trials (the seed: 1000), 100 test trials, and 8,000 windows per epoch
# (the seed: all ~1.7M), so 400 steps of batch 20 per epoch. Runs two trainings at a time, one torch thread each.
# KINDS and LRS choose the rows (e.g. KINDS=relational LRS=1.0e-4 bash scripts/table_6_1.sh), SCHEDULE
# the learning-rate schedule (constant, or cosine: runs named KIND_cosine_lrLR); the evaluation scores
# every trained kind, rate and schedule found under OUT (EVALUATE=0 skips it), from 8,192 rollout starts: with
# 512, the 1-frame means of the best models and of constant velocity (about 1 mm) were within sampling noise of
# each other; the evaluation prints each model's difference from constant velocity with its interval.
# SETS adds --set options to every training and TAG names them (e.g. TAG=_predict
# SETS=model.relational.free_motion=predict: runs named relational_predict_lr1.0e-3, the relational model
# with its free-motion rule when predicting).
set -euo pipefail
OUT=${OUT:-runs/table_6_1}
TRAIN_TRIALS=${TRAIN_TRIALS:-200}
TEST_TRIALS=${TEST_TRIALS:-100}
EPOCH_SAMPLES=${EPOCH_SAMPLES:-8000}
EPOCHS=${EPOCHS:-50}
KINDS=${KINDS:-additive direct relational}
LRS=${LRS:-1.0e-3 1.0e-4 1.0e-5}
SCHEDULE=${SCHEDULE:-constant}
EVALUATE=${EVALUATE:-1}
TAG=${TAG:-}
read -r -a SETS <<< "${SETS:-}"
mkdir -p "$OUT"
[ -f "$OUT/train/manifest.json" ] || physlearn data generate --config configs/data/train.yaml --out "$OUT/train" --set trials="$TRAIN_TRIALS" --no-progress
[ -f "$OUT/test/manifest.json" ] || physlearn data generate --config configs/data/test.yaml --out "$OUT/test" --set trials="$TEST_TRIALS" --no-progress
physlearn data inspect "$OUT/train"
train() {  # kind lr (written 1.0e-4: YAML 1.1 reads a bare 1e-4 as a string)
  local name="$1${TAG}_lr$2" extra=()
  [ "$SCHEDULE" = constant ] || name="$1${TAG}_${SCHEDULE}_lr$2"
  for option in "${SETS[@]}"; do extra+=(--set "$option"); done
  [ -f "$OUT/$name/checkpoints/epoch_$(printf %04d "$EPOCHS").pt" ] && return 0
  physlearn predictor pretrain --config configs/predictor.yaml --no-progress \
    --set run_dir="$OUT/$name" --set train_data="$OUT/train" --set test_data="$OUT/test" \
    --set model.kind="$1" --set lr="$2" --set lr_schedule="$SCHEDULE" --set epochs="$EPOCHS" \
    --set epoch_samples="$EPOCH_SAMPLES" --set test_samples=5000 --set threads=1 "${extra[@]}" > "$OUT/$name.log" 2>&1
}
running=0
for kind in $KINDS; do
  for lr in $LRS; do
    train "$kind" "$lr" &
    running=$((running + 1))
    if [ "$running" -ge 2 ]; then wait -n; running=$((running - 1)); fi
  done
done
wait
[ "$EVALUATE" = 1 ] || exit 0
physlearn predictor evaluate "$OUT"/*_lr*/checkpoints/epoch_00[1-5]0.pt \
  --data "$OUT/test" --rollouts 8192 --json "$OUT/evaluation.json" | tee "$OUT/table.md"
