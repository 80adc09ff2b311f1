# A proposed change of the default recipe (docs/RESULTS.md, Table 3). In the recipe's 5M-frame runs the
# deadline's ramp raised tau from 0.1 at 288k frames, while the training SR there was still climbing (Ours
# 0.07 / 0.30 / 0.47 and A2C-VN 0.06 / 0.07 / 0.44 over the level's thirds); at every later level it stayed
# flat near 0.2-0.35. The gate at 0.7 never opened on the 106 goals, and the images were augmented only
# from 80% of the frames. The same command with two schedule changes: tau 0.1 held for the first tenth of
# the frames (the chain held it for 1M), and the images augmented from the gate's deadline on (tau 1 by half
# the frames), so that half the run trains on the images it is evaluated on. Ours, two seeds, 5M frames,
# read as experiments/table3-recipe.yml reads its runs:
#   python benchmarks/reproduce_paper.py --experiment experiments/recipe-held-start.yml --seeds 1
# Paused at 1,303,680 frames (its checkpoint resumes it): on all 106 goals tau 0.1 read 0.54 at 750k frames
# on the images as stored, below the gate's 0.7, so the ramp alone raised tau (docs/AUX_A2C.md).
section: recipe-held-start
log_root: runs/recipe
recipe: true
envs: [VisNav-Real-v0]
methods: [ours]
seeds: [1, 2]
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
robustness_eval: {distinct_goals: true}
hyperparams:
  curriculum: {start: 0.1, step: 0.1, threshold: 0.7, window: 500, hold_until: 0.1, full_difficulty_by: 0.5}
  augmentation_start: [curriculum, 0.5]
