# docs/LOG.md block 'paper'
section: paper
log_root: runs/paper
methods: [paac, ours]
seeds: [1]
envs: [VisNav-Real-v0]
