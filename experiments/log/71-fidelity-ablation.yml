# docs/LOG.md block 'fidelity-ablation':
# Issue 51's ablation on the same setting: Ours with the means (its seeds 1-3 are fidelity-scale-mean's),
# w/o Att and w/o Att&Dyn, five seeds each, a method and seed at a time.
section: fidelity-ablation
log_root: runs/fidelity
methods: [ours, ours_no_att, ours_no_att_dyn]
seeds: [1, 2, 3, 4, 5]
envs: [VisNav-Real-v0]
frames: 1000000
curriculum: [0.1, 1000000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.1]
distinct_goals: true
no_augmentation: true
method_hyperparams:
  ours:
    aux_options:
      attention_reconstruction: {reduction: mean}
    gradient_share_interval: 100
log:
  records: docs/results/runs/fidelity
  trainings:
  - {methods: [ours], seeds: [1]}
  - {methods: [ours_no_att], seeds: [1]}
  - {methods: [ours_no_att_dyn], seeds: [1]}
  - {methods: [ours], seeds: [2]}
  - {methods: [ours_no_att], seeds: [2]}
  - {methods: [ours_no_att_dyn], seeds: [2]}
  - {methods: [ours], seeds: [3]}
  - {methods: [ours_no_att], seeds: [3]}
  - {methods: [ours_no_att_dyn], seeds: [3]}
  - {methods: [ours], seeds: [4]}
  - {methods: [ours_no_att], seeds: [4]}
  - {methods: [ours_no_att_dyn], seeds: [4]}
  - {methods: [ours], seeds: [5]}
  - {methods: [ours_no_att], seeds: [5]}
  - {methods: [ours_no_att_dyn], seeds: [5]}
