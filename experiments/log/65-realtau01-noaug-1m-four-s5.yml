# docs/LOG.md block 'realtau01-noaug-1m-four-s5':
# Fifth seeds of realtau01-noaug-1m-four for UNREAL, A2C-VN and Ours, a method at a time, reported
# beside their first four (PAAC's seed 5 is the next Section's).
section: realtau01-noaug-1m-four-s5
log_root: runs/real-tau01
methods: [unreal, a2c_vn, ours]
seeds: [1, 2, 3, 4, 5]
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
  - {methods: [unreal], seeds: [5]}
  - {methods: [a2c_vn], seeds: [5]}
  - {methods: [ours], seeds: [5]}
