# docs/LOG.md block 'housetau05-1m-recon':
# The same as housetau05-1m, with ten times each method's weight of reconstructing the goal's view.
section: housetau05-1m-recon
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
method_hyperparams:
  ours:
    aux_weights: {attention_reconstruction: 0.1}
  a2c_vn:
    aux_weights: {reconstruction: 1.0}
log: {records: docs/results/runs/house-tau05}
