# docs/LOG.md block 'housegate1m-fix4':
# Reports section 21's runs beside its own.
section: housegate1m-fix4
log_root: runs/house2
methods: [ours_no_att, ours_no_att_dyn]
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
log:
  records: docs/results/runs/house-fix2
  trainings:
  - {methods: [ours_no_att], seeds: [1, 2]}
