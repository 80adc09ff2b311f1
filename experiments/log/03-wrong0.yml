# docs/LOG.md block 'wrong0'
section: wrong0
log_root: runs/investigate
methods: [paac, unreal, a2c_vn, ours, ours_no_att, ours_no_att_dyn]
seeds: [1, 2]
envs: [VisNav-Real-v0]
curriculum: [0.1, 200000]
wrong_terminate_reward: 0
