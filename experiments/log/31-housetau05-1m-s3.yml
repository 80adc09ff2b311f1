# docs/LOG.md block 'housetau05-1m-s3'
section: housetau05-1m-s3
log_root: runs/house-tau05
methods: [ours]
seeds: [1, 2, 3]
envs: [VisNav-House-v0]
frames: 1000000
curriculum: [0.05, 1000000]
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.05]
wrong_terminate_reward: 0
log:
  records: docs/results/runs/house-tau05
  trainings:
  - {methods: [ours], seeds: [3]}
