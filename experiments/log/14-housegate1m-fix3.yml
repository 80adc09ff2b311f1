# docs/LOG.md block 'housegate1m-fix3':
# After the normals fix (section 19): new samples of the renders, so a log root of their own again.
section: housegate1m-fix3
log_root: runs/house2
methods: [ours_no_att_dyn]
seeds: [1, 2]
envs: [VisNav-House-v0]
gated_curriculum: [0.05, 0.05, 0.3]
wrong_terminate_reward: 0
frames: 1000000
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.05]
log: {records: docs/results/runs/house-fix2}
