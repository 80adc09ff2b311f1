# docs/LOG.md block 'housetau05-1m-lrdecay':
# The same, with the learning rate decaying to 0 over the 1M frames instead of over the paper's 4e7.
section: housetau05-1m-lrdecay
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
wrong_terminate_reward: 0
hyperparams: {learning_rate_decay_frames: 1000000.0}
log: {records: docs/results/runs/house-tau05}
