# docs/LOG.md block 'housetau05-1m-depth02s2':
# Its second seeds, reported beside section 26's.
section: housetau05-1m-depth02s2
log_root: runs/house-tau05
methods: [ours, a2c_vn]
seeds: [1, 2]
envs: [VisNav-House-v0]
frames: 1000000
curriculum: [0.05, 1000000]
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.05]
wrong_terminate_reward: 0
hyperparams:
  aux_weights: {depth_prediction: 0.2}
log:
  records: docs/results/runs/house-tau05
  trainings:
  - {methods: [ours, a2c_vn], seeds: [2]}
