# docs/LOG.md block 'house'
section: house
log_root: runs/house
methods: [paac, unreal, a2c_vn, ours]
seeds: [1]
envs: [VisNav-House-v0]
frames: 300000
curriculum: [0.1, 200000]
wrong_terminate_reward: 0
late_frames: 100000
