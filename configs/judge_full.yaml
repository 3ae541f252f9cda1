# Judgements at people's budget (docs/judgements.md), the full scale: 20 held-out worlds x 3 seeds.
#   physlearn experiment judge --config judge_full
# Add agents as {name, kind: rqn|experimenter, checkpoint: PATH}. About 20 s of ideal observer per 2,700-frame trial
# on one core: 3 agents x 60 trials is about an hour of one core (--set ideal_observer=false: minutes).
name: judge_full
worlds: 20
seeds: 3
trial_frames: 2700     # 45 s at 60 frames a second: people's longest reading time (1.5 times their 1,800-frame trial)
agents:
  - {name: passive, kind: passive}
  - {name: random, kind: random}
  - {name: catch, kind: catch}
catch_actions: 1000000   # the comparison's budget
catch_minutes: 15.0
# The learner: the perceiving one (segments through perceptual noise, sigma calibrated so that passive play gives
# about people's passive judgements at 30 s; docs/perceiving.md). The noise-free learners
# (gradient, observer) name every world from 5 s of watching whatever plays, so they cannot tell agents apart.
learner:
  method: segments
  segments:
    sigma: 0.5
    collisions: true   # collisions read through the noise (docs/perceiving.md)
    held: true         # segments go on while a puck is held
