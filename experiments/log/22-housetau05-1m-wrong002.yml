# docs/LOG.md block 'housetau05-1m-wrong002':
# The same as housetau05-1m, with a small cost for a terminate away from the goal.
section: housetau05-1m-wrong002
log_root: runs/house-tau05
methods: [ours, a2c_vn]
seeds: [1]
envs: [VisNav-House-v0]
frames: 1000000
curriculum: [0.05, 1000000]
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.05]
wrong_terminate_reward: -0.02
log: {records: docs/results/runs/house-tau05}
