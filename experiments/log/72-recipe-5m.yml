# docs/LOG.md block 'recipe-5m':
# Issue 53's Table 3 by the default command (experiments/table3-recipe.yml): 5M frames of
# `sb3-aux train --env VisNav-Real-v0` on all 106 goals, Ours and A2C-VN two seeds each, one method and
# seed per call, read at tau 1 every 250k frames and, at the end, on the distinct goals too.
section: recipe-5m
log_root: runs/recipe
recipe: true
envs: [VisNav-Real-v0]
methods: [ours, a2c_vn]
seeds: [1, 2]
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
robustness_eval: {distinct_goals: true}
log:
  records: docs/results/runs/recipe
  trainings:
  - {methods: [ours], seeds: [1]}
  - {methods: [ours], seeds: [2]}
  - {methods: [a2c_vn], seeds: [1]}
  - {methods: [a2c_vn], seeds: [2]}
