# docs/LOG.md block 'realtau01-noaug-1m-gate3-aug2-lr-s2'
section: realtau01-noaug-1m-gate3-aug2-lr-s2
log_root: runs/real-tau01
methods: [ours, a2c_vn]
seeds: [1, 2]
envs: [VisNav-Real-v0]
frames: 500000
gated_curriculum: [1, 0.1, 0.7]
wrong_terminate_reward: 0
distinct_goals: true
fine_tune: [gate1s0.1t0.7-wrong0-distinct-from_gate1s0.1t0.7-wrong0-distinct-noaug-from_gate0.6s0.1t0.7-wrong0-distinct-noaug-from_gate0.2s0.1t0.7-wrong0-distinct-noaug-from_tau0.1-wrong0-distinct-noaug_1000000_500000_500000_500000,
  '500000']
fine_tune_label: section51
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
checkpoint_frames: 100000
checkpoint_eval: [200, 1]
hyperparams: {learning_rate: 0.00035}
log:
  records: docs/results/runs/real-tau01
  trainings:
  - {methods: [ours], seeds: [2]}
  - {methods: [a2c_vn], seeds: [2]}
