!!python/object/apply:collections.OrderedDict
- - - algo
    - aux_a2c
  - - conf_file
    - /work/main/zoo_configs/ours.yml
  - - device
    - auto
  - - env
    - VisNav-Real-v0
  - - env_kwargs
    - distinct_goals: true
  - - eval_env_kwargs
    - null
  - - eval_episodes
    - 5
  - - eval_freq
    - -1
  - - gym_packages
    - []
  - - hyperparams
    - augmentation_start:
      - curriculum
      - 0.5
      curriculum:
        full_difficulty_by: 0.4
        hold_until: 0.2
        start: 0.1
        step: 0.1
        threshold: 0.7
        window: 500
      learning_rate: 0.0007
      learning_rate_drops:
      - - 0.6
        - 0.5
  - - log_folder
    - runs/recipe/ours-recipe-learning_rate0.0007-curriculum_start0.1_step0.1_threshold0.7_window500_hold_until0.2_full_difficulty_by0.4-augmentation_startcurriculumto0.5-learning_rate_drops0.6to0.5-distinct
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
    - 5000000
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
    - 250000
  - - save_replay_buffer
    - false
  - - seed
    - 1
  - - storage
    - null
  - - study_name
    - null
  - - tensorboard_log
    - runs/recipe/ours-recipe-learning_rate0.0007-curriculum_start0.1_step0.1_threshold0.7_window500_hold_until0.2_full_difficulty_by0.4-augmentation_startcurriculumto0.5-learning_rate_drops0.6to0.5-distinct/tensorboard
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
