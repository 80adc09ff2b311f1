# Issue 57's measurement, aux_weighting: gradient_cosine. Frames to SR 0.8 on the dataset in the setting where the
# project reads that figure (LOG sections 63-73: tau 0.1 held for 1M frames, A2C-VN's reward, distinct
# goals, the images as stored; checkpoints every 100k read at tau 0.1), Ours with each weighting on the
# same five seeds (experiments/weighting-{fixed,gradient_cosine,uncertainty}.yml), paired by seed:
#   python benchmarks/reproduce_paper.py --experiment experiments/weighting-gradient_cosine.yml --seeds 1
section: weighting-gradient_cosine
log_root: runs/weighting
methods: [ours]
seeds: [1, 2, 3, 4, 5]
envs: [VisNav-Real-v0]
frames: 1000000
curriculum: [0.1, 1000000]
wrong_terminate_reward: 0
late_frames: 100000
success_thresholds: [0.8, 0.5, 0.3]
threshold_window: 500
checkpoint_frames: 100000
checkpoint_eval: [200, 0.1]
distinct_goals: true
no_augmentation: true
hyperparams: {aux_weighting: gradient_cosine}
