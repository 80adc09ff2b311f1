# docs/LOG.md block 'house05s2'
section: house05s2
log_root: runs/house
methods: [paac, unreal, a2c_vn, ours, ours_no_att, ours_no_att_dyn]
seeds: [2]
envs: [VisNav-House-v0]
frames: 300000
curriculum: [0.05, 200000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
log: {records: docs/results/runs/house}
