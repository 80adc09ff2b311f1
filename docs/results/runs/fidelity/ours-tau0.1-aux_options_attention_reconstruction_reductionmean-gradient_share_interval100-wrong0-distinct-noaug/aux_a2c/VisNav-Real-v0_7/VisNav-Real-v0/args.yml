!!python/object/apply:collections.OrderedDict
- - - algo
    - aux_a2c
  - - conf_file
    - /work/main/zoo_configs/paper/ours.yml
  - - device
    - auto
  - - env
    - VisNav-Real-v0
  - - env_kwargs
    - augment: false
      distinct_goals: true
      wrong_terminate_reward: 0.0
  - - eval_env_kwargs
    - null
  - - eval_episodes
    - 5
  - - eval_freq
    - -1
  - - gym_packages
    - []
  - - hyperparams
    - aux_options:
        attention_reconstruction:
          reduction: mean
      callback:
      - sb3_aux.common.callbacks.CurriculumCallback:
          end: 1.0
          ramp_start_frames: 1000000
          start: 0.1
      gradient_share_interval: 100
  - - log_folder
    - runs/fidelity/ours-tau0.1-aux_options_attention_reconstruction_reductionmean-gradient_share_interval100-wrong0-distinct-noaug
  - - log_interval
    - -1
  - - max_total_trials
    - null
  - - n_eval_envs
    - 1
  - - n_evaluations
    - null
  - - n_jobs
    - 1
  - - n_startup_trials
    - 10
  - - n_timesteps
    - 1000000
  - - n_trials
    - 500
  - - no_optim_plots
    - false
  - - num_threads
    - 1
  - - optimization_log_path
    - null
  - - optimize_hyperparameters
    - false
  - - progress
    - false
  - - pruner
    - median
  - - sampler
    - tpe
  - - save_freq
    - 100000
  - - save_replay_buffer
    - false
  - - seed
    - 5
  - - storage
    - null
  - - study_name
    - null
  - - tensorboard_log
    - runs/fidelity/ours-tau0.1-aux_options_attention_reconstruction_reductionmean-gradient_share_interval100-wrong0-distinct-noaug/tensorboard
  - - track
    - false
  - - trained_agent
    - ''
  - - trial_id
    - null
  - - truncate_last_trajectory
    - true
  - - uuid
    - false
  - - vec_env
    - dummy
  - - verbose
    - 1
  - - wandb_entity
    - null
  - - wandb_group
    - null
  - - wandb_project_name
    - sb3
  - - wandb_tags
    - []
