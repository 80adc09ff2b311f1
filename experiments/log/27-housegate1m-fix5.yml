# docs/LOG.md block 'housegate1m-fix5':
# Ours' seed 1 under the gate after the normals fix, reported beside both ablations' runs of sections 21-22
# (its seed 2, in the same records, is housegate1m-fix6's).
section: housegate1m-fix5
log_root: runs/house2
methods: [ours, ours_no_att, ours_no_att_dyn]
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
method_seeds:
  ours: [1]
log:
  records: docs/results/runs/house-fix2
  trainings:
  - {methods: [ours], seeds: [1]}
