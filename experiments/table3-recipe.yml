# Table 3 by the default command (issue 53, item 4): the dataset at full difficulty on augmented
# images, 5M frames of `sb3-aux train --env VisNav-Real-v0` per method and seed (zoo_configs/, not the
# paper's files), checkpoints every 250k frames read on 200 episodes at full difficulty.
# Ours and A2C-VN two seeds each, PAAC and UNREAL one; one method and seed per call on a core:
#   python benchmarks/reproduce_paper.py --experiment experiments/table3-recipe.yml --methods ours --seeds 1
# then the block from every run: ... --experiment experiments/table3-recipe.yml --report-only
# The runs train on all 106 goal views; robustness_eval also reads the final models on the distinct
# ones only, the task list of the chain of fine-tunes that this recipe replaces (LOG sections 40-62).
section: recipe-5m
log_root: runs/recipe
recipe: true
envs: [VisNav-Real-v0]
methods: [paac, unreal, a2c_vn, ours]
seeds: [1, 2]
method_seeds: {paac: [1], unreal: [1]}
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
robustness_eval: {distinct_goals: true}
