#!/usr/bin/env bash
# Table 6.1 at reduced scale (see docs/README_predictor.md): Additive and Direct, lr 1e-4 and 1e-5,
# checkpoints at 10-50 epochs, batch 20, scored against the baselines on a held-out test set.
# Reduced: 200 training trials (the seed: 1000), 100 test trials, and 8,000 windows per epoch
# (the seed: all ~1.7M), so 400 steps of batch 20 per epoch. Runs two trainings at a time, one torch thread each.
set -euo pipefail
OUT=${OUT:-runs/table_6_1}
TRAIN_TRIALS=${TRAIN_TRIALS:-200}
TEST_TRIALS=${TEST_TRIALS:-100}
EPOCH_SAMPLES=${EPOCH_SAMPLES:-8000}
EPOCHS=${EPOCHS:-50}
mkdir -p "$OUT"
[ -f "$OUT/train/manifest.json" ] || physlearn data generate --config configs/data/train.yaml --out "$OUT/train" --set trials="$TRAIN_TRIALS" --no-progress
[ -f "$OUT/test/manifest.json" ] || physlearn data generate --config configs/data/test.yaml --out "$OUT/test" --set trials="$TEST_TRIALS" --no-progress
physlearn data inspect "$OUT/train"
train() {  # kind lr (written 1.0e-4: YAML 1.1 reads a bare 1e-4 as a string)
  physlearn predictor pretrain --config configs/predictor.yaml --no-progress \
    --set run_dir="$OUT/$1_lr$2" --set train_data="$OUT/train" --set test_data="$OUT/test" \
    --set model.kind="$1" --set lr="$2" --set epochs="$EPOCHS" --set epoch_samples="$EPOCH_SAMPLES" \
    --set test_samples=5000 --set threads=1
}
train additive 1.0e-4 & train additive 1.0e-5 & wait
train direct 1.0e-4 & train direct 1.0e-5 & wait
physlearn predictor evaluate "$OUT"/{additive,direct}_lr1.0e-{4,5}/checkpoints/epoch_00[1-5]0.pt \
  --data "$OUT/test" --rollouts 512 --json "$OUT/evaluation.json" | tee "$OUT/table.md"
