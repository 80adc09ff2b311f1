# docs/LOG.md block 'realtau01-noaug-1m-s2':
# Second seeds of that chain, each step reported beside its first seed.
section: realtau01-noaug-1m-s2
log_root: runs/real-tau01
methods: [ours, a2c_vn]
seeds: [1, 2]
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
log:
  records: docs/results/runs/real-tau01
  trainings:
  - {methods: [ours], seeds: [2]}
  - {methods: [a2c_vn], seeds: [2]}
