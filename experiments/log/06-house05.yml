# docs/LOG.md block 'house05':
# Reported when seed 1 and PAAC's seed 2 had finished; section 14 adds the other seeds 2.
section: house05
log_root: runs/house
methods: [paac, unreal, a2c_vn, ours, ours_no_att, ours_no_att_dyn]
seeds: [1, 2]
envs: [VisNav-House-v0]
frames: 300000
curriculum: [0.05, 200000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.3, 0.2]
threshold_window: 500
log:
  trainings:
  - {methods: [paac, unreal, a2c_vn, ours, ours_no_att, ours_no_att_dyn], seeds: [1]}
  - {methods: [paac], seeds: [2]}
