# Table 2 on DMHouse's room (issue 56): the six methods, 8M frames each of the default command,
# `sb3-aux train --env VisNav-Room-v0` (zoo_configs/, not the paper's files), checkpoints every 250k
# frames read on 200 episodes at full difficulty; the final models on 1,000 episodes of the held-out
# layouts 0-99 (each episode of the fixed task list draws its own layout). Frames to a training SR
# of 0.99 (the paper's convergence) and 0.8. Ours and A2C-VN two seeds, the others one; one method
# and seed per call on a core:
#   python benchmarks/reproduce_paper.py --experiment experiments/table2-room.yml --methods ours --seeds 1
# then the block from every run: ... --experiment experiments/table2-room.yml --report-only
section: table2-room
log_root: runs/room
recipe: true
envs: [VisNav-Room-v0]
methods: [paac, unreal, a2c_vn, ours, ours_no_att, ours_no_att_dyn]
seeds: [1, 2]
method_seeds: {paac: [1], unreal: [1], ours_no_att: [1], ours_no_att_dyn: [1]}
frames: 8.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
success_thresholds: [0.99, 0.8]
