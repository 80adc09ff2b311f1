# docs/LOG.md block 'realtau01-noaug':
# realtau01-distinct with the stored images shown as captured, for training and evaluation.
section: realtau01-noaug
log_root: runs/real-tau01
methods: [ours, a2c_vn]
seeds: [1]
envs: [VisNav-Real-v0]
frames: 500000
curriculum: [0.1, 500000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.1]
distinct_goals: true
no_augmentation: true
log: {records: docs/results/runs/real-tau01}
