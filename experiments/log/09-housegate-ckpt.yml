# docs/LOG.md block 'housegate-ckpt'
section: housegate-ckpt
log_root: runs/house
methods: [a2c_vn]
seeds: [1]
envs: [VisNav-House-v0]
gated_curriculum: [0.05, 0.05, 0.3]
wrong_terminate_reward: 0
frames: 300000
eval_episodes: 200
late_frames: 50000
success_thresholds: [0.8, 0.5, 0.3]
threshold_window: 500
checkpoint_frames: 50000
checkpoint_eval: [200, 0.05]
log: {records: docs/results/runs/house-ckpt}
