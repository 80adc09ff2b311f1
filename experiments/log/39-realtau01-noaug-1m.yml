# docs/LOG.md block 'realtau01-noaug-1m':
# realtau01-noaug to 1M frames (its first 500k frames replay realtau01-noaug's runs exactly).
section: realtau01-noaug-1m
log_root: runs/real-tau01
methods: [ours, a2c_vn]
seeds: [1]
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
log: {records: docs/results/runs/real-tau01}
