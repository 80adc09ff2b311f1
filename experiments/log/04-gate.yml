# docs/LOG.md block 'gate'
section: gate
log_root: runs/investigate
methods: [paac]
seeds: [1]
envs: [VisNav-Real-v0]
gated_curriculum: [0.1, 0.1, 0.4]
wrong_terminate_reward: 0
