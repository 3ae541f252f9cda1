# The general training set (dissertation section 3.1): random setups and start states,
# 30% with the random interactor, independently 30% without pair forces.
name: train
trials: 1000
frames_per_trial: 1800
interactive_fraction: 0.3
no_force_fraction: 0.3
seed: 1
trials_per_shard: 50
workers: 2
