# docs/LOG.md block 'housegate1m'
section: housegate1m
log_root: runs/house
methods: [ours, unreal, a2c_vn]
seeds: [1, 2]
envs: [VisNav-House-v0]
gated_curriculum: [0.05, 0.05, 0.3]
wrong_terminate_reward: 0
frames: 1000000
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
log: {records: docs/results/runs/house}
