# docs/LOG.md block 'recipe-held-start-distinct' (section 76). A proposed change of the default recipe
# (docs/RESULTS.md, Table 3; docs/AUX_A2C.md, "The default recipe"):
# recipe-held-start.yml's schedule on the distinct goal views. Of the candidate runs before it:
# - on all 106 goals the training SR at tau 0.1 stops near 0.54 even held and on the images as stored
#   (recipe-held-start.yml), below the gate's 0.7, so the gate cannot open there;
# - on the distinct goals without a hold (recipe-distinct-goals.yml) the deadline's ramp raised tau at
#   288k frames, while the training SR was 0.18-0.3, and every 288k after: the gate never opened (0.47-0.56);
# - on the distinct goals held at tau 0.1 to 1M (log/75-recipe-chain-one-run.yml) the first level reached 0.91, and
#   the gate then opened level after level ahead of the ramp (tau 0.3 to 0.6 in 130k frames, tau 1 at 1.63M).
# So: tau 0.1 held for a tenth of the frames (500k of 5M; on the distinct goals the level reads 0.68 there),
# tau 1 by half of them, the images augmented from the gate's last level or half the frames, at the default's
# 1.4e-3 with its drop, which the tests' small grid passes with (docs/AUX_A2C.md, seed 1 0.915 at 200k).
# Ours, seed 1, 5M frames, read on the distinct goals (its task list) and on all 106. It read 0.841 there at
# 5M (0.473 on all 106), 0.8 at tau 1 from 4.25M; the chain's schedule at 7e-4 (section 75) read 0.935, from 3.5M:
#   python benchmarks/reproduce_paper.py --experiment experiments/log/76-recipe-held-start-distinct.yml
section: recipe-held-start-distinct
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
  curriculum: {start: 0.1, step: 0.1, threshold: 0.7, window: 500, hold_until: 0.1, full_difficulty_by: 0.5}
  augmentation_start: [curriculum, 0.5]
log:
  records: docs/results/runs/recipe-held-start-distinct
