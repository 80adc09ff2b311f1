# Table 4 by the default command (issue 56): the houses' models (experiments/pretrain-house.yml: Ours
# and A2C-VN, 8M frames) fine-tuned on the dataset, 5M frames each of `sb3-aux train --env
# VisNav-Real-v0 -i <its model>` (the recipe's schedules start again), at full difficulty on augmented
# images, checkpoints every 250k frames read on 200 episodes at full difficulty; against
# experiments/table3-recipe.yml's runs from scratch, of the same 5M frames. Train the source
# experiment's runs first, then:
#   python benchmarks/reproduce_paper.py --experiment experiments/table4-house.yml --methods ours --seeds 1
section: table4-house
log_root: runs/table4
recipe: true
fine_tune_from: pretrain-house.yml
envs: [VisNav-Real-v0]
methods: [a2c_vn, ours]
seeds: [1]
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
