# Judgements at people's budget (docs/judgements.md), small: a few minutes on 2 cores, for a quick look and tests.
#   physlearn experiment judge --config judge_small
# 2 held-out worlds x 1 seed x 4 agents, one 2,700-frame trial each; the learner reads z at 5, 10, 20, 30 and 45 s
# of world time, the ideal observer the same frames. The identification-progress experimenter is trained first, in
# the run dir, against this learner, briefly. The verdict: the default (configs/judge.yaml).
name: judge_small
worlds: 2
seeds: 1
trial_frames: 2700     # 45 s at 60 frames a second: people's longest reading time (1.5 times their 1,800-frame trial)
parallel: 2
agents:
  - {name: passive, kind: passive}
  - {name: random, kind: random}
  - {name: catch, kind: catch}     # checkpoint '': a catch agent pre-trained in the run dir (catch_actions)
  - {name: id_progress, kind: experimenter, reward: id_progress}
catch_actions: 300000   # about a minute or two serial; 20,000 left an agent that never grabbed
catch_minutes: 3.0
experimenter:
  episodes: 16
  worlds: 8
  episode_actions: 60
  epsilon: {start: 1.0, decay: 0.85, every_episodes: 1, floor: 0.05}
  eval_worlds: 0
learner:
  method: segments
  segments:
    sigma: 0.8
    collisions: true   # collisions read through the noise (docs/perceiving.md)
    held: true         # segments go on while a puck is held
    contacts: true     # and through contacts: touching pucks move as seen, the free ones are scored
    held_mass: true    # the held puck is scored too: how it follows the cursor shows its mass
