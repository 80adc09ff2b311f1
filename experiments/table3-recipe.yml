# Table 3 by the default command (issue 53, item 4): the dataset at full difficulty on augmented
# images, 5M frames of `sb3-aux train --env VisNav-Real-v0` per method and seed (zoo_configs/, not the
# paper's files), checkpoints every 250k frames read on 200 episodes at full difficulty.
# Ours and A2C-VN two seeds each, PAAC and UNREAL one; one method and seed per call on a core:
#   python benchmarks/reproduce_paper.py --experiment experiments/table3-recipe.yml --methods ours --seeds 1
# then the block from every run: ... --experiment experiments/table3-recipe.yml --report-only
# The runs train on the environment's default goals, the distinct goal views (56 of the bundled file's
# 106); robustness_eval also reads the final models on all 106, A2C-VN's task list. Its own log root:
# runs/recipe holds the runs of the default before (LOG section 74: every goal, under the same labels).
section: table3
log_root: runs/table3
recipe: true
envs: [VisNav-Real-v0]
methods: [paac, unreal, a2c_vn, ours]
seeds: [1, 2]
method_seeds: {paac: [1], unreal: [1]}
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
robustness_eval: {distinct_goals: false}
