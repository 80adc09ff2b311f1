# docs/LOG.md block 'realtau01-paac-halflr':
# PAAC at half the learning rate on the two seeds that collapsed at 700k-750k frames.
section: realtau01-paac-halflr
log_root: runs/real-tau01
methods: [paac]
seeds: [4, 5]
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
hyperparams: {learning_rate: 0.00035}
log:
  records: docs/results/runs/real-tau01
  trainings:
  - {methods: [paac], seeds: [4]}
  - {methods: [paac], seeds: [5]}
