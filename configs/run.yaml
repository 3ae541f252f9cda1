# The main job, `physlearn run`: the comparison (configs/compare.yaml's keys) scaled to one held-out world,
# one random seed and four methods, so it finishes within 15 minutes on 2 cores.
# Every key: physlearn experiment compare --print-config. Change any with --set KEY=VALUE; re-running resumes.
name: main
worlds: 1
seeds: 1
methods: [concurrent, catch, random, passive]   # catch: the catch agent plays on, no curiosity
parallel_units: 1
video_actions: 240
pretrain:
  kind: relational            # its loss still moves on a new world's frames; the LSTM's hardly does (README, "The relational predictor")
  conditioned: true           # setup-conditioned (docs/conditioned.md): each unit infers its world z online and reports identification
  free_motion: predict        # free pucks by the free step with z's pair forces
  train_trials: 100
  test_trials: 20
  lr: 1.0e-3
  batch_size: 256
  epochs: 6
  epoch_samples: 100000
  catch_actions: 800000       # the budget: catch pre-training actions (all worlds)
  catch_minutes: 6.0          # optional cap in minutes (0: none); the report says when it cut the stage
active:
  frames: 100000
  eval_every: 10000
  test_trials: 10
  test_rollouts: 64
  predictor:
    lr: 3.0e-4
    batch_size: 256
  knowledge:
    hypotheses: 512           # the observer weighs a uniform sample of 512 setups with the true one (all 3,645: about a minute a unit)
  identification:
    ideal_hypotheses: 128     # the ideal observer scores the followed world beside the learner's z (128 setups with the true one; 512: +50 s a unit)
