# A proposed change of the default recipe (docs/RESULTS.md, Table 3): the default command with the goals
# drawn among the distinct goal views only (56 of the bundled dataset's 106, LOG section 40), nothing else
# changed. On all 106 goals the training SR at tau 0.1 stops near 0.5 (LOG section 39; the recipe's runs;
# recipe-held-start.yml's 0.54 at 750k frames on the images as stored), so the 0.7 gate never opened and
# the deadline's ramp alone raised tau; on the distinct goals the same level reads 0.68 / 0.84 / 0.91 at
# 500k / 750k / 1M frames (log/75-recipe-chain-one-run.yml; LOG section 45: 0.64 / 0.79 / 0.89), so the
# gate can follow the learner. Unlike log/75-recipe-chain-one-run.yml it keeps the default's schedules and rate,
# which the tests' small grid passes with; as a default the goals would fall back to all goal states on a
# dataset without distinct views (the small grid refuses distinct_goals=True). Ours, seed 1, 5M frames,
# read on the distinct goals (its task list) and on all 106:
#   python benchmarks/reproduce_paper.py --experiment experiments/recipe-distinct-goals.yml --seeds 1
# Paused at 1,471,040 frames (its checkpoint resumes it): without a hold the ramp raised tau at 288k frames,
# at a training SR of 0.18-0.3, and every 288k after; the gate never opened (docs/AUX_A2C.md).
section: recipe-distinct-goals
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
