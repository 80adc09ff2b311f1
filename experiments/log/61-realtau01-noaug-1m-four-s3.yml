# docs/LOG.md block 'realtau01-noaug-1m-four-s3':
# Third seeds of realtau01-noaug-1m-four, a method at a time, reported beside its first two.
section: realtau01-noaug-1m-four-s3
log_root: runs/real-tau01
methods: [paac, unreal, a2c_vn, ours]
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
log:
  records: docs/results/runs/real-tau01
  trainings:
  - {methods: [paac], seeds: [3]}
  - {methods: [unreal], seeds: [3]}
  - {methods: [a2c_vn], seeds: [3]}
  - {methods: [ours], seeds: [3]}
