!!python/object/apply:collections.OrderedDict
- - - augmentation_start
    - null
  - - aux_tasks
    - ours_no_att_dyn
  - - callback
    - - sb3_aux.common.callbacks.CurriculumCallback:
          end: 1.0
          ramp_start_frames: 1000000
          start: 0.1
  - - curriculum
    - null
  - - ent_coef
    - 0.001
  - - env_kwargs
    - augment: false
      distinct_goals: true
      wrong_terminate_reward: 0.0
  - - gamma
    - 0.99
  - - learning_rate
    - 0.0007
  - - learning_rate_decay_frames
    - 40000000.0
  - - learning_rate_drops
    - null
  - - max_grad_norm
    - 0.5
  - - n_envs
    - 16
  - - n_steps
    - 20
  - - n_timesteps
    - 10000000.0
  - - policy
    - NavPolicy
  - - replay_buffer_size
    - 2000
  - - vf_coef
    - 0.5
