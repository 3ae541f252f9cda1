# The test set: half passive, half with the random interactor; random setups and start states.
name: test
trials: 200
frames_per_trial: 1800
interactive_fraction: 0.5
no_force_fraction: 0.0
seed: 2
trials_per_shard: 50
workers: 2
