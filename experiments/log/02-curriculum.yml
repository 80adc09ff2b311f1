# docs/LOG.md block 'curriculum'
section: curriculum
log_root: runs/investigate
methods: [paac, ours]
seeds: [1]
envs: [VisNav-Real-v0]
curriculum: [0.1, 200000]
