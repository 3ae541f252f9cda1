# Judgements at people's budget (docs/judgements.md), the small default: a few minutes on 2 cores.
#   physlearn experiment judge
# 2 held-out worlds x 1 seed x 3 agents, one 2,700-frame trial each; the learner reads z at 5, 10, 20, 30 and 45 s
# of world time, the ideal observer the same frames.
# The full run: --config judge_full. Every key: physlearn experiment judge --print-config. Re-running resumes.
name: judge
worlds: 2
seeds: 1
trial_frames: 2700     # 45 s at 60 frames a second: people's longest reading time (1.5 times their 1,800-frame trial)
agents:
  - {name: passive, kind: passive}
  - {name: random, kind: random}
  - {name: catch, kind: catch}     # checkpoint '': a catch agent pre-trained in the run dir (catch_actions)
catch_actions: 300000   # about a minute or two serial; 20,000 left an agent that never grabbed
catch_minutes: 3.0
# The learner: the perceiving one (segments through perceptual noise, sigma calibrated so that passive play gives
# about people's passive judgements at 30 s; docs/perceiving.md). The noise-free learners
# (gradient, observer) name every world from 5 s of watching whatever plays, so they cannot tell agents apart.
learner:
  method: segments
  segments:
    sigma: 0.5
    collisions: true   # collisions read through the noise (docs/perceiving.md)
    held: true         # segments go on while a puck is held
