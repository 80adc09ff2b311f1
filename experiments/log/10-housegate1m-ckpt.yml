# docs/LOG.md block 'housegate1m-ckpt':
# Before section 16: its block reports these seed-2 runs, which replaced its own (made without checkpoints).
section: housegate1m-ckpt
log_root: runs/house
methods: [unreal, a2c_vn]
seeds: [2]
envs: [VisNav-House-v0]
gated_curriculum: [0.05, 0.05, 0.3]
wrong_terminate_reward: 0
frames: 1000000
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.05]
log: {records: docs/results/runs/house}
