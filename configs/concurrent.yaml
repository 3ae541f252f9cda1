# The concurrent framework (dissertation 5.2): `physlearn train concurrent --config configs/concurrent.yaml`.
# Every key: `physlearn train concurrent --print-config`; override with --set key=value.
# The predictor and agent checkpoints are the small ones `physlearn run` makes; point them at
# runs/predictor/checkpoints/latest.pt and runs/catch/checkpoints/latest.pt after
# `physlearn predictor pretrain` and `physlearn agent pretrain-catch`.
run_dir: runs/concurrent
setup: [0, 3, 0, 3, -3, 0, B]     # the dissertation's concurrent-training world
frames: 200000
eval_every: 20000
predictor:
  checkpoint: runs/main/pretrain/predictor/checkpoints/latest.pt
  lr: 1.0e-4
  batch_size: 1024
agent_checkpoint: runs/main/pretrain/catch/checkpoints/latest.pt
intrinsic:
  kind: loss_drop
  lambda_free: 1000.0             # chapter 7: loss drops are tiny, so lambda_r >= 1e3
  lambda_held: 1500.0
rqn:                              # how the RQN trains (replay, learner, exploration)
  epsilon:
    start: 0.5
    decay: 0.99
    every_episodes: 1
    floor: 0.05
epsilon_restart:
  below: 0.0                      # > 0 restarts epsilon when the intrinsic reward fades (chapter 7)
rollout:
  workers: 1
  worlds_per_worker: 64
  chunk_actions: 16
