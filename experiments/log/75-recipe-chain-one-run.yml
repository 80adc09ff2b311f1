# A measurement for the default recipe's fix (docs/RESULTS.md, Table 3): the chain of fine-tunes that reached
# 0.827 at 4M frames (experiments/log/ 39, 41-43, 45, 47, 48) as one run of the default command, with the
# chain's goals and learning rate where the recipe departs from them. The chain trained 1M frames at
# tau 0.1, 500k from tau 0.2 and 500k from tau 0.6 under the 0.7 gate (each fine-tune set its start),
# 500k at tau 1 on the images as stored, 1.5M on augmented ones, the last 1M of them at half Table 1's
# 7e-4, all on the distinct goal views (56 of the 106).
# The recipe's 5M-frame runs (0.320 on all goals, 0.512 on the distinct ones) differ from it in all
# of: tau 0.1 held for no frames (the ramp raised it at 288k), tau 1 at 2.5M, augmentation from 4M,
# twice the learning rate, all 106 goals. This run keeps the chain's schedule in frames (hold to 1M,
# tau 1 by 2M, augmentation from 2.5M, half the rate from 3M) and 1M more at the end, so that its 4M
# checkpoint reads against the chain and its 5M model against Table 3's recipe rows. Where it
# reaches the chain and recipe-held-start.yml (the schedule alone) does not, the goals or the rate are
# the recipe's fault. It is no candidate default itself: at 7e-4 the tests' small grid trains too
# slowly, and it has no distinct goal view (docs/AUX_A2C.md, "The default recipe"). Ours, seed 1,
# read on the distinct goals (its task list) and on all 106. It read 0.935 there at 5M frames (0.526 on
# all 106), 0.875 at 4M where the chain read 0.827, and 0.8 at tau 1 from 3.5M (LOG section 75):
#   python benchmarks/reproduce_paper.py --experiment experiments/log/75-recipe-chain-one-run.yml
section: recipe-chain-one-run
log_root: runs/recipe
recipe: true
envs: [VisNav-Real-v0]
methods: [ours]
seeds: [1]
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
distinct_goals: true
robustness_eval: {distinct_goals: false}
hyperparams:
  learning_rate: 7.0e-4
  curriculum: {start: 0.1, step: 0.1, threshold: 0.7, window: 500, hold_until: 0.2, full_difficulty_by: 0.4}
  augmentation_start: [curriculum, 0.5]
  learning_rate_drops: [[0.6, 0.5]]
log:
  records: docs/results/runs/recipe-chain-one-run
