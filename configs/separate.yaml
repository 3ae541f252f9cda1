# The separate framework (dissertation 5.1): `physlearn train separate --config configs/separate.yaml`.
# Loops of: train the RQN against the frozen predictor's loss, then play frames_per_loop frames
# with it, each of which trains the predictor once.
run_dir: runs/separate
setup: [0, 3, 0, 3, -3, 0, B]
frames: 200000
eval_every: 20000
predictor:
  checkpoint: runs/main/pretrain/predictor/checkpoints/latest.pt
  lr: 1.0e-4
  batch_size: 1024
agent_checkpoint: runs/main/pretrain/catch/checkpoints/latest.pt
intrinsic:
  kind: loss
  lambda_free: 1.0
  lambda_held: 1.5
  extrinsic_weight: 0.0       # the frozen loss alone (README, "An agent that learns its reward")
separate:
  agent_actions_per_loop: 20000
  frames_per_loop: 40000
  play_epsilon: 0.05
rqn:                              # how the RQN trains (replay, learner, exploration)
  epsilon:
    start: 0.5
    decay: 0.99
    every_episodes: 1
    floor: 0.05
rollout:
  workers: 1
  worlds_per_worker: 64
  chunk_actions: 16
