# docs/LOG.md block 'fidelity-scale-mean'
section: fidelity-scale-mean
log_root: runs/fidelity
methods: [ours]
seeds: [1, 2, 3]
envs: [VisNav-Real-v0]
frames: 1000000
curriculum: [0.1, 1000000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.1]
distinct_goals: true
no_augmentation: true
method_hyperparams:
  ours:
    aux_options:
      attention_reconstruction: {reduction: mean}
    gradient_share_interval: 100
log:
  records: docs/results/runs/fidelity
  trainings:
  - {methods: [ours], seeds: [1]}
  - {methods: [ours], seeds: [2]}
  - {methods: [ours], seeds: [3]}
