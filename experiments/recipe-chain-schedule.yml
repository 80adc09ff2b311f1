# A measurement for the default recipe's fix (docs/AUX_A2C.md, "The default recipe"): the chain's
# schedule (experiments/log/75-recipe-chain-one-run.yml: tau 0.1 held for a fifth of the frames, tau 1 by two
# fifths, augmentation from half, half the rate from three fifths) at the default recipe's 1.4e-3
# instead of the chain's 7e-4, on the distinct goal views. Of the runs before it:
# - the chain's schedule at 7e-4 (log/75-recipe-chain-one-run.yml) read 0.680 / 0.835 / 0.910 at tau 0.1 at
#   500k / 750k / 1M frames, its gate then opened level after level, and it trained at 0.88 at tau 1;
# - the held start at 1.4e-3 (log/76-recipe-held-start-distinct.yml) read 0.575 at 500k at tau 0.1, its gate
#   opened once (657k) and the ramp did the rest.
# The small grid passes on seed 1 with the chain's schedule at 1.4e-3 (0.845 at 200k) and not at 7e-4
# (0.475). So: does the dataset need the lower rate, or the longer hold? Ours, seed 1, 5M frames,
# read on the distinct goals (its task list) and on all 106:
#   python benchmarks/reproduce_paper.py --experiment experiments/recipe-chain-schedule.yml --seeds 1
section: recipe-chain-schedule
log_root: runs/recipe
recipe: true
envs: [VisNav-Real-v0]
methods: [ours]
seeds: [1, 2]
frames: 5.0e+6
checkpoint_frames: 250000
checkpoint_eval: [200, 1]
threads: 1
distinct_goals: true
robustness_eval: {distinct_goals: false}
hyperparams:
  curriculum: {start: 0.1, step: 0.1, threshold: 0.7, window: 500, hold_until: 0.2, full_difficulty_by: 0.4}
  augmentation_start: [curriculum, 0.5]
  learning_rate_drops: [[0.6, 0.5]]
