augmentation_start:
- curriculum
- 0.5
aux_tasks: ours
curriculum:
  full_difficulty_by: 0.5
  hold_until: 0.1
  start: 0.1
  step: 0.1
  threshold: 0.7
  window: 500
ent_coef: 0.001
gamma: 0.99
learning_rate: 0.0014
learning_rate_decay_frames: 40000000.0
learning_rate_drops:
- - 0.75
  - 0.5
max_grad_norm: 0.5
n_envs: 16
n_steps: 20
n_timesteps: 10000000.0
policy: NavPolicy
replay_buffer_size: 2000
vf_coef: 0.5
