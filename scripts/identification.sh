#!/usr/bin/env bash
# Identification at README scale (issue 19; docs/conditioned.md, "Measures"): WORLDS held-out worlds x SEEDS
# seeds x passive and random play, one 1,800-frame trial each, scored by `physlearn predictor identify` with
# METHODS at 30 ... 1,800 frames. The worlds are drawn from WORLD_SEED among the setups no pre-training trial of
# the checkpoint used (its training set's manifest, which must still be where it was); each
# (world, seed, play) is its own one-trial set (seed = the trial's start state and interactor). The per-set
# JSON lands in OUT/identify_<world>_<seed>_<play>/identification.json.
#   CKPT=runs/conditioned/checkpoints/latest.pt WORLDS=10 SEEDS=3 bash scripts/identification.sh
set -euo pipefail
CKPT=${CKPT:?the conditioned checkpoint}
OUT=${OUT:-runs/identification}
WORLDS=${WORLDS:-10}
SEEDS=${SEEDS:-3}
WORLD_SEED=${WORLD_SEED:-19}
METHODS=${METHODS:-gradient,observer,ideal}
FRAMES=${FRAMES:-1800}
HEADROOM=${HEADROOM:-200}
WINDOWS=${WINDOWS:-1000}  # the regret's windows a trial
SET=${SET:-}  # more `--set KEY=VALUE` for identify, e.g. SET="--set segments.sigma=0.15"
mkdir -p "$OUT"
mapfile -t setups < <(python - "$WORLDS" "$WORLD_SEED" "$CKPT" <<'PY'
import json, sys
import numpy as np
from physlearn.data.shards import read_manifest
from physlearn.runs import load_checkpoint
from physlearn.world.setups import WorldSetup, random_setup
_, meta = load_checkpoint(sys.argv[3])
trained = {WorldSetup.parse(s) for s in read_manifest(meta["train_data"]["dir"]).get("setups", [])}
rng = np.random.default_rng(int(sys.argv[2]))
chosen = []
while len(chosen) < int(sys.argv[1]):
    setup = random_setup(rng)
    if setup not in trained and setup not in chosen:  # held out: no pre-training trial used it
        chosen.append(setup)
        print(json.dumps(setup.to_list(), separators=(",", ":")))
PY
)
for w in "${!setups[@]}"; do
  for seed in $(seq 1 "$SEEDS"); do
    for play in passive random; do
      fraction=0.0; [ "$play" = random ] && fraction=1.0
      name="${w}_${seed}_${play}"
      [ -f "$OUT/set_$name/manifest.json" ] || physlearn data generate --config configs/data/test.yaml \
        --out "$OUT/set_$name" --set trials=1 --set trials_per_shard=1 --set workers=0 --set seed="$((100 * seed + w))" \
        --set frames_per_trial="$FRAMES" --set interactive_fraction="$fraction" --set "setup=${setups[$w]}" --no-progress
      [ -f "$OUT/identify_$name/identification.json" ] || physlearn predictor identify "$CKPT" \
        --data "$OUT/set_$name" --out "$OUT/identify_$name" --trials 1 --methods "$METHODS" \
        --headroom-windows "$HEADROOM" --windows "$WINDOWS" $SET > "$OUT/identify_$name.log"
    done
  done
done
echo "wrote $OUT/identify_*/identification.json"
