# The comparison (dissertation 6.4, over more worlds and random seeds), sized to finish within an hour on 2 cores:
#   physlearn experiment compare --config configs/compare.yaml
# 10 held-out worlds x 3 seeds x 7 methods (general: the control arm on other, random worlds), 24,000 frames of
# experience each, with the relational predictor (README, "The relational predictor": it is the model whose loss
# still moves on a new world's frames, so it is the one that can show a difference between ways of playing).
# Every key: physlearn experiment compare --print-config. Re-running resumes.
name: compare
worlds: 10
seeds: 3
methods: [separate, concurrent, infogain, catch, random, passive, general]   # catch: the catch agent plays on, no curiosity
parallel_units: 2
video_actions: 240
pretrain:
  kind: relational
  train_trials: 200
  test_trials: 40
  lr: 1.0e-3
  batch_size: 256
  epochs: 10
  epoch_samples: 100000
  catch_actions: 1000000      # the budget: catch pre-training actions (all worlds)
  catch_minutes: 0.0          # optional cap in minutes (0: none); the report says when it cut the stage
active:
  frames: 24000
  eval_every: 8000
  test_trials: 10
  test_samples: 5000
  test_rollouts: 32
  rqn:
    learn_start: 800
    agent:
      target_update_every: 20   # 4,800 actions a unit, 800 before learn_start: 500 updates, 25 target copies
    epsilon:
      start: 0.2                # a unit's 24,000 frames finish few 1,800-frame episodes, so the per-episode decay hardly acts
  predictor:
    lr: 3.0e-4
    batch_size: 256
  separate:
    agent_actions_per_loop: 15000   # ~1,800 RQN updates a phase: enough for the curiosity return to rise (README)
    frames_per_loop: 8000     # 3 loops
  rollout:
    worlds_per_worker: 16     # each world then plays about 1,500 frames (one trial, as a person's) for the observer
    chunk_actions: 16
  knowledge:
    hypotheses: 128           # the observer weighs a uniform sample of 128 setups with the true one (all 3,645: 58 CPU-s a unit)
separate_intrinsic:
  kind: loss
  extrinsic_weight: 0.0       # the agent phase trains on the frozen loss alone (with catch added it kept catching)
concurrent_intrinsic:
  kind: loss_drop
  lambda_free: 1000.0
  lambda_held: 1500.0
