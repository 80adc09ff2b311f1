# docs/LOG.md block 'realtau01-noaug-1m-four':
# realtau01-noaug-1m's command for PAAC and UNREAL, a method and seed at a time, reported beside
# Ours' and A2C-VN's two seeds of it: frames to 0.8 for the four main methods in one setting.
section: realtau01-noaug-1m-four
log_root: runs/real-tau01
methods: [paac, unreal, a2c_vn, ours]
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
  - {methods: [paac], seeds: [1]}
  - {methods: [unreal], seeds: [1]}
  - {methods: [paac], seeds: [2]}
  - {methods: [unreal], seeds: [2]}
