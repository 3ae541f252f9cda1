#!/usr/bin/env bash
# World-specific learning (docs/world-gain.md): each model kind's Table 6.1 checkpoint (epochs EPOCH,
# learning rate LR) is continued on FRAMES fresh frames (a comma-separated list) of each of WORLDS held-out
# worlds and, as the control, on as many frames of other random worlds; SEEDS seeds per world.
# With no variables set it makes the published table: the relational model without the free-motion rule, with it
# in training (always) and when predicting (predict), and the Additive LSTM, at 100,000 and 600,000 frames,
# 5 worlds x 2 seeds (23 min at 7546fee on the 2-core machine shared with other jobs, load ~4.7; about
# 23 CPU-min, so ~12 min on an idle 2-core machine).
# Needs scripts/table_6_1.sh to have run (TABLE). PARALLEL continuations at once (Ray tasks, one torch thread each;
# 1: one by one, the same numbers); the rule-predict rows score the none rows' continuations (the same weights).
set -euo pipefail
TABLE=${TABLE:-runs/table_6_1}
KINDS=${KINDS:-relational relational_always relational_predict additive}
LR=${LR:-1.0e-3}
EPOCH=${EPOCH:-0050}
FRAMES=${FRAMES:-100000,600000}
WORLDS=${WORLDS:-5}
SEEDS=${SEEDS:-2}
OUT=${OUT:-runs/world_gain}
PARALLEL=${PARALLEL:-2}
LABEL=$(echo $KINDS | tr ' ' '_')
mkdir -p "$OUT"
checkpoints=""
for kind in $KINDS; do checkpoints="$checkpoints${checkpoints:+,}$TABLE/${kind}_lr$LR/checkpoints/epoch_$EPOCH.pt"; done
python "$(dirname "$0")/world_gain.py" --set out="$OUT" --set label="$LABEL" --set "checkpoints=[$checkpoints]" --set pretrain_data="$TABLE/train" \
  --set "frames=[$FRAMES]" --set worlds="$WORLDS" --set seeds="$SEEDS" --set parallel="$PARALLEL" | tee "$OUT/$LABEL.log"
