# docs/LOG.md block 'realtau01-noaug-1m-gate3':
# realtau01-noaug-1m-gate2's runs on for 500k frames at tau 1 (the gate starts at its end), their final
# models also read on A2C-VN's augmented images.
section: realtau01-noaug-1m-gate3
log_root: runs/real-tau01
methods: [ours, a2c_vn]
seeds: [1]
envs: [VisNav-Real-v0]
frames: 500000
gated_curriculum: [1, 0.1, 0.7]
wrong_terminate_reward: 0
distinct_goals: true
no_augmentation: true
fine_tune: [gate0.6s0.1t0.7-wrong0-distinct-noaug-from_gate0.2s0.1t0.7-wrong0-distinct-noaug-from_tau0.1-wrong0-distinct-noaug_1000000_500000,
  '500000']
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
checkpoint_frames: 100000
checkpoint_eval: [200, 1]
robustness_eval: {augment: true}
log: {records: docs/results/runs/real-tau01}
