# docs/LOG.md block 'realtau01-photoonly-1m-gate-aug':
# realtau01-photoonly-1m's models fine-tuned for 500k frames on augmented images under the gate from tau 0.2.
section: realtau01-photoonly-1m-gate-aug
log_root: runs/real-tau01
methods: [ours, a2c_vn]
seeds: [1]
envs: [VisNav-Real-v0]
frames: 500000
gated_curriculum: [0.2, 0.1, 0.7]
wrong_terminate_reward: 0
distinct_goals: true
fine_tune: [tau0.1-wrong0-distinct-aug_max_crop0, '1000000']
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
checkpoint_frames: 100000
checkpoint_eval: [200, 1]
log: {records: docs/results/runs/real-tau01}
