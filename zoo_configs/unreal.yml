# rl-zoo3 hyperparameters of UNREAL, the default recipe: the paper's learner and tasks (below) with
# the schedules that this project's runs found to train a navigator on the dataset, as one run
# (docs/AUX_A2C.md, "The default recipe"). The paper's literal configuration, which collapses there,
# is zoo_configs/paper/unreal.yml (sb3-aux train --method unreal --paper).
#
# The method: pixel control + reward prediction + value replay.
# Values: PAPER.md Table 1 (learning rate 7e-4 decaying linearly toward 0 over 4e7 frames; RMSprop
# alpha 0.99 / eps 1e-5 are AuxA2C's defaults), with twice the learning rate on the dataset and the
# room (the default recipe); task weights: the `unreal` preset.
#   sb3-aux train --method unreal --env VisNav-Real-v0 -f logs
# Sim-to-real fine-tuning (paper Table 4): train on VisNav-House-v0, then
#   sb3-aux train --method unreal --env VisNav-Real-v0 -i logs/aux_a2c/VisNav-House-v0_1/VisNav-House-v0.zip

VisNav-House-v0:
  n_timesteps: !!float 8e6
  policy: NavPolicy
  aux_tasks: unreal
  n_envs: 16
  n_steps: 20
  gamma: 0.99
  learning_rate: !!float 7e-4  # Table 1's, under which the houses' gate was found
  learning_rate_decay_frames: !!float 4e7
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  replay_buffer_size: 2000
  # The houses' success gate (docs/LOG.md sections 15-22): tau from 0.05, up 0.05 at a training
  # SR of 0.3; the rest of the recipe is AuxA2C's defaults (the houses have no augmentation).
  curriculum: {start: 0.05, step: 0.05, threshold: 0.3, window: 500}
  learning_rate_drops: [[0.75, 0.5]]

VisNav-Room-v0:
  n_timesteps: !!float 8e6
  policy: NavPolicy
  aux_tasks: unreal
  n_envs: 16
  n_steps: 20
  gamma: 0.99
  learning_rate: !!float 1.4e-3  # the default recipe: twice Table 1's 7e-4 (docs/AUX_A2C.md)
  learning_rate_decay_frames: !!float 4e7
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  replay_buffer_size: 2000
  # DMHouse's room (issue 56): the default recipe's schedules, AuxA2C's defaults (the room renders
  # its images unaugmented).

VisNav-Real-v0:
  n_timesteps: !!float 1e7
  policy: NavPolicy
  aux_tasks: unreal
  n_envs: 16
  n_steps: 20
  gamma: 0.99
  learning_rate: !!float 1.4e-3  # the default recipe: twice Table 1's 7e-4 (docs/AUX_A2C.md)
  learning_rate_decay_frames: !!float 4e7
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  replay_buffer_size: 2000
  # Goals among the distinct goal views where the dataset has any (56 of the bundled file's 106;
  # every goal of a file without, such as the tests' small grid): the environment's default, spelled
  # out. A goal whose view is nearest in pixels to a wrong place slows the learning of every other
  # goal (docs/AUX_A2C.md, "The default recipe").
  env_kwargs: {distinct_goals: auto}
  # The default recipe's schedules (AuxA2C's defaults, spelled out; section 75 as one run): tau 0.1 for
  # the first fifth of the frames, then a success gate, up 0.1 whenever 500 training episodes at the
  # current tau succeed at 0.7 (sections 45-49), and at tau 1 by two fifths at the latest
  # (docs/AUX_A2C.md's small grid); the images as stored until the gate opens at tau 1, augmented after
  # (sections 43-46, 49-54), and from half the frames at the latest; half the learning rate for the
  # last two fifths (sections 53-54, 61, 75). The reward of a wrong terminate is the environments'
  # default, A2C-VN's 0 (sections 1-4).
  curriculum: {start: 0.1, step: 0.1, threshold: 0.7, window: 500, hold_until: 0.2, full_difficulty_by: 0.4}
  augmentation_start: [curriculum, 0.5]
  learning_rate_drops: [[0.6, 0.5]]
