# docs/LOG.md block 'housetau05-300k-res128':
# 128x128 images instead of 84x84, for the first 300k frames of housetau05-1m.
section: housetau05-300k-res128
log_root: runs/house-tau05
methods: [ours]
seeds: [1]
envs: [VisNav-House-v0]
frames: 300000
curriculum: [0.05, 300000]
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.05]
wrong_terminate_reward: 0
resolution: 128
log: {records: docs/results/runs/house-tau05}
