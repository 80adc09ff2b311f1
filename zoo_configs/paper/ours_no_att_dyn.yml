# The paper's literal configuration of Ours w/o Att and Dyn, one name away from the default recipe:
#   sb3-aux train --method ours_no_att_dyn --paper --env VisNav-Real-v0
# It is not the default: on the dataset its reward (-0.1 for a wrong terminate) and curriculum (tau
# 0.3 rising to 1 on a fixed ramp) make every method learn never to terminate, SR about 0
# (docs/LOG.md sections 1-3). The default recipe, zoo_configs/ours_no_att_dyn.yml, differs in the
# reward, the curriculum, the augmentation's and the learning rate's schedules (docs/AUX_A2C.md).
# Every run of docs/LOG.md was trained from this file (benchmarks/reproduce_paper.py uses it).
#
# rl-zoo3 hyperparameters of Ours w/o Att and Dyn: Ours without the attention reconstruction and the dynamics (pixel control, depth prediction, reward prediction, value replay).
# Values: PAPER.md Table 1 (learning rate 7e-4 decaying linearly toward 0 over 4e7 frames,
# RMSprop alpha 0.99 / eps 1e-5 are AuxA2C's defaults); task weights: the `ours_no_att_dyn` preset.
#   sb3-aux train --method ours_no_att_dyn --paper --env VisNav-Real-v0 -f logs
# Sim-to-real fine-tuning (paper Table 4): train on VisNav-House-v0, then
#   sb3-aux train --method ours_no_att_dyn --paper --env VisNav-Real-v0 -i logs/aux_a2c/VisNav-House-v0_1/VisNav-House-v0.zip

VisNav-House-v0:
  n_timesteps: !!float 8e6
  policy: NavPolicy
  # The paper's reward and no schedule of the default recipe's (AuxA2C's defaults since it):
  env_kwargs:
    wrong_terminate_reward: -0.1
  curriculum: null
  augmentation_start: null
  learning_rate_drops: null
  aux_tasks: ours_no_att_dyn
  n_envs: 16
  n_steps: 20
  gamma: 0.99
  learning_rate: !!float 7e-4
  learning_rate_decay_frames: !!float 4e7
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  replay_buffer_size: 2000

VisNav-Room-v0:
  n_timesteps: !!float 8e6
  policy: NavPolicy
  # The paper's reward and no schedule of the default recipe's (AuxA2C's defaults since it):
  env_kwargs:
    wrong_terminate_reward: -0.1
  curriculum: null
  augmentation_start: null
  learning_rate_drops: null
  aux_tasks: ours_no_att_dyn
  n_envs: 16
  n_steps: 20
  gamma: 0.99
  learning_rate: !!float 7e-4
  learning_rate_decay_frames: !!float 4e7
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  replay_buffer_size: 2000

VisNav-Real-v0:
  n_timesteps: !!float 1e7
  policy: NavPolicy
  # The paper's reward and no schedule of the default recipe's (AuxA2C's defaults since it):
  env_kwargs:
    wrong_terminate_reward: -0.1
    distinct_goals: false  # A2C-VN's goals: every state facing a wall or edge
  curriculum: null
  augmentation_start: null
  learning_rate_drops: null
  aux_tasks: ours_no_att_dyn
  n_envs: 16
  n_steps: 20
  gamma: 0.99
  learning_rate: !!float 7e-4
  learning_rate_decay_frames: !!float 4e7
  ent_coef: 0.001
  vf_coef: 0.5
  max_grad_norm: 0.5
  replay_buffer_size: 2000
  # The paper's curriculum, complexity 0.3 rising to 1.0, on A2C-VN's timing: held until 0.5M frames,
  # full difficulty from 4.5M (docs/FIDELITY.md).
  callback:
    - sb3_aux.common.callbacks.CurriculumCallback:
        start: 0.3
        end: 1.0
        ramp_start_frames: 500000
        ramp_end_frames: 4500000
