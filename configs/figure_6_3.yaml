# Dissertation Figure 6.3's protocol (section 6.4.1), reduced to finish within an hour on 2 cores beside the
# comparison (configs/compare.yaml):
#   physlearn experiment figure-6-3 --config figure_6_3
# The dissertation's two worlds and three held-out worlds x 2 seeds x 3 loops of: the RQN trains against the frozen
# predictor's loss, it and the random agent each record episodes, a copy of the predictor continues on each
# recording (lr 1e-4, batch 20), tested every 2 epochs. The predictor is the relational model, as in the
# comparison. Every key: --print-config. Every reduction of scale is listed in the report. Re-running resumes.
name: figure_6_3
held_out_worlds: 3
seeds: 2
loops: 3
agent_actions: 15000         # as the comparison's separate phase: enough for the curiosity return to rise
episodes: 8
episode_actions: 100
epochs: 10
test_every: 2
test_samples: 2000
test_rollouts: 32
lr: 1.0e-4
batch_size: 20
pretrain:
  kind: relational
  train_trials: 60
  test_trials: 10
  epochs: 4
  epoch_samples: 50000
  batch_size: 256
  lr: 1.0e-3
  catch_actions: 300000       # the budget (counts, not minutes)
  catch_minutes: 0.0
