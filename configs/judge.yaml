# Judgements at people's budget (docs/judgements.md), the verdict: one command, within an hour on 2 cores.
#   physlearn experiment judge
# 20 held-out worlds x 3 seeds x 12 agents, one 2,700-frame trial each; the perceiving learner reads z at 5, 10, 20,
# 30 and 45 s of world time, the ideal observer the same frames of the first ideal_worlds worlds (about 18 CPU-s a
# trial). First the run trains, in its directory, the catch agent and every experimenter with checkpoint '' (each
# against this learner, on the experimenter section's budget, never on these worlds); then it plays and reads, each
# stage `parallel` Ray tasks at once. Minutes: --config judge_small. Every key: --print-config. Re-running resumes.
name: judge
worlds: 20
seeds: 3
trial_frames: 2700     # 45 s at 60 frames a second: people's longest reading time (1.5 times their 1,800-frame trial)
ideal_worlds: 1        # the ideal observer on every agent's trials of world 0 (3 seeds): 33 trials, about 10 CPU-min
perceivers: 8          # the learner reads each trial as 8 perceivers (own noise draws, shared rollouts), scores their means
parallel: 2
agents:
  - {name: passive, kind: passive}
  - {name: random, kind: random}
  - {name: random_skills, kind: random_skills}   # a random skill every 6 actions: the experimenters before they learn
  - {name: catch, kind: catch}     # checkpoint '': a catch agent pre-trained in the run dir (catch_actions)
  - {name: id_progress, kind: experimenter, reward: id_progress}
  - {name: id_progress_q, kind: experimenter, reward: id_progress, questions: random,   # told the trial's question,
     reward_baseline: passive}   # paid what its play adds over a passive twin of the same world
  - {name: gamma_progress, kind: experimenter, reward: gamma_progress, reward_scale: 1000}   # loss differences of 1e-5..1e-3
  - {name: loss, kind: experimenter, reward: loss, reward_scale: 100}   # about 0.01 an episode unscaled
  - {name: loss_drop, kind: experimenter, reward: loss_drop, reward_scale: 1000}
  - {name: info_gain, kind: experimenter, reward: info_gain}   # the ideal observer's entropy drop, 64 hypotheses
  # The headroom references: people's two experiments scripted on the skills, no training (the instrument's check:
  # can any play beat watching with this learner? docs/judgements.md, "Headroom: scripted experiments").
  - {name: encroach, kind: encroach}   # bring the asked pair together (force) or every pair by turns
  - {name: throw, kind: throw}         # throw one puck at another, pair by pair: collisions for mass
catch_actions: 300000   # a minute or two serial; 20,000 left an agent that never grabbed
catch_minutes: 5.0
# The experimenters' shared training (physlearn experimenter train's keys): 240 episodes of 120 actions in 8 worlds
# at once, a skill chosen every 6 actions (docs/experimenter.md, "Choosing skills"), epsilon 1 -> 0.05 by about
# episode 150. About 4 CPU-min an agent (7 with a passive twin). The scales put each reward in id_progress's range per
# episode (measured: docs/experimenter.md, "The rewards").
experimenter:
  episodes: 240
  worlds: 8
  episode_actions: 120
  action_mode: skills
  skill_repeat: 6
  agent: {hidden: 32, gamma: 0.95, batch_size: 64, target_update_every: 100}
  learn_start: 400       # decisions: a skills run has 6 times fewer transitions than a primitive one
  replay_ratio: 64
  epsilon: {start: 1.0, decay: 0.98, every_episodes: 1, floor: 0.05}
  eval_worlds: 0        # the judge is the evaluation
# The learner: the perceiving one (segments through perceptual noise, sigma calibrated so that passive play gives
# about people's passive judgements at 30 s; docs/perceiving.md). The noise-free learners (gradient, observer) name
# every world from 5 s of watching whatever plays, so they cannot tell agents apart.
learner:
  method: segments
  segments:
    sigma: 0.8
    collisions: true   # collisions read through the noise (docs/perceiving.md)
    held: true         # segments go on while a puck is held
    contacts: true     # and through contacts: touching pucks move as seen, the free ones are scored
    held_mass: true    # the held puck is scored too: how it follows the cursor shows its mass
