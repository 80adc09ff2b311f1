# docs/LOG.md block 'housetau05-1m-recon03':
# Thirty times Ours' attention-reconstruction weight, seed 1: the dose response of housetau05-1m-recon's lever.
section: housetau05-1m-recon03
log_root: runs/house-tau05
methods: [ours]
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
    aux_weights: {attention_reconstruction: 0.3}
log: {records: docs/results/runs/house-tau05}
