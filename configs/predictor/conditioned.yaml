# The setup-conditioned relational predictor (docs/conditioned.md): the relational model reads a world latent z
# (a force coefficient per pair, a log2-mass per puck), set from each training trial's true setup except on
# prior_share of the trials (z at the prior mean: the world unknown). The free-motion rule takes the free pucks
# when predicting (predict), with the pair forces z gives. The budget (10 x 300,000 windows) is the best measured
# on the earlier (Chipmunk) world (39 min on a busy 2-core machine, 1,600 trials x 600 frames); on the current
# world the largest re-run is 5 x 200,000 (docs/conditioned.md, "Scaling"), and the ratios fall with the budget.
run_dir: runs/conditioned
train_data: data/train
test_data: data/test
model:
  kind: relational
  relational:
    width: 64
    free_motion: predict
    conditioned: true
lr: 1.0e-3
lr_schedule: cosine
epochs: 10
batch_size: 64
epoch_samples: 300000
test_samples: 20000
checkpoint_every: 1
prior_share: 0.2
seed: 0
threads: 1
