# A proposed change of the default recipe (docs/RESULTS.md, Table 3): on the bundled dataset's 106 goals
# the recipe's gate at 0.7 never opened (the training SR at tau 0.1 tops out near 0.5), so tau rose on the
# deadline's ramp alone, from 288k frames while the SR at tau 0.1 was still rising (0.07, 0.30, 0.47 over
# the level's thirds), and the images were augmented only from 80% of the frames. The same command with
# tau 0.1 held for the first tenth of the frames (the chain held it for 1M), a gate that also opens where
# the learner stops improving (plateau_after: the windowed SR not 0.02 above its best at the current tau
# for 2.5% of the frames, 125k), so that it needs no threshold tuned to a dataset, and the images
# augmented from the gate's deadline (tau 1 by half the frames) on; Ours, two seeds, 5M frames, read as
# experiments/table3-recipe.yml reads its runs:
#   python benchmarks/reproduce_paper.py --experiment experiments/recipe-reachable-gate.yml --seeds 1
section: recipe-reachable-gate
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
  curriculum: {start: 0.1, step: 0.1, threshold: 0.7, window: 500, hold_until: 0.1, full_difficulty_by: 0.5,
               plateau_after: 0.025, plateau_delta: 0.02}
  augmentation_start: [curriculum, 0.5]
