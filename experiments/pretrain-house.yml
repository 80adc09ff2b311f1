# The houses' models that Table 4's second source fine-tunes (issue 56): Ours and A2C-VN, 8M frames
# each of the default command on the houses, `sb3-aux train --env VisNav-House-v0` (zoo_configs/, the
# houses' success gate), checkpoints every 250k frames read on 200 episodes at full difficulty;
# the final models on 1,000 episodes of the held-out houses 0-99.
#   python benchmarks/reproduce_paper.py --experiment experiments/pretrain-house.yml --methods ours --seeds 1
section: pretrain-house
log_root: runs/house
recipe: true
envs: [VisNav-House-v0]
methods: [a2c_vn, ours]
seeds: [1]
frames: 8.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
