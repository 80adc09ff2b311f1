# docs/LOG.md block 'realtau01-collide-s4':
# The blocked-move cost from the first frame, seed 4: does it prevent PAAC's collapse (realtau01-paac-s4-collide
# recovered from it), and what does it do to A2C-VN's and Ours' frames to 0.8?
section: realtau01-collide-s4
log_root: runs/real-tau01
methods: [paac, a2c_vn, ours]
seeds: [4]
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
collision_reward: -0.01
log:
  records: docs/results/runs/real-tau01
  trainings:
  - {methods: [paac], seeds: [4]}
  - {methods: [a2c_vn], seeds: [4]}
  - {methods: [ours], seeds: [4]}
