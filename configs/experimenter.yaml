# The experimenter (docs/experimenter.md): `physlearn experimenter train --config configs/experimenter.yaml`.
# Every key is listed by `physlearn experimenter train --print-config`; override with --set key=value.
# This budget trains in a few minutes on 2 cores: 400 episodes of 60 actions, 8 worlds at once.
seed: 0
run_dir: runs/experimenter
episodes: 400               # each a new random setup (held-out setups never), the learner from the prior
worlds: 8
episode_actions: 60         # 300 frames
questions: none             # none | random (a drawn question per episode, the RQN's input) | mass | force:AB ...
held_out_every: 5
eval_worlds: 16             # at the end: the trained agent, random and passive on the same held-out worlds
eval_actions: 120
eval_checkpoints: [3, 6, 12, 24, 60, 120]
replay_capacity: 100000
learn_start: 2000
replay_ratio: 8.0
agent:
  hidden: 22
  gamma: 0.9
  lr: 0.001
  batch_size: 128
  target_update_every: 250
epsilon:                    # over finished episodes, all worlds together
  start: 1.0
  decay: 0.99
  every_episodes: 1
  floor: 0.05
learner:
  checkpoint: ""            # empty: a fresh conditioned model (the free-step likelihood needs no weights)
  collisions: true          # clean two-puck collisions weighed by their momentum balance
reward:
  kind: id_progress         # id_progress | gamma_progress (try scale 1000) | loss | loss_drop | info_gain (the ideal observer)
  scale: 1.0
noisy_tv:
  puck: -1                  # -1: off (the reference world); 0-3 kicks puck A-D every frame
  impulse: 0.3
