# docs/LOG.md block 'realtau01-paac-s4-nocollide'
section: realtau01-paac-s4-nocollide
log_root: runs/real-tau01
methods: [paac]
seeds: [4]
envs: [VisNav-Real-v0]
frames: 300000
curriculum: [0.1, 300000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.1]
distinct_goals: true
no_augmentation: true
fine_tune: [tau0.1-wrong0-distinct-noaug, '1000000']
log: {records: docs/results/runs/real-tau01}
