"""Regenerate every generated block of docs/LOG.md: each section's reproduce_paper.py commands.

    python benchmarks/regenerate_results.py --from-records            # the archived sections, from their records
    python benchmarks/regenerate_results.py                           # from scratch: trains every run first
    python benchmarks/regenerate_results.py --sections house05s2 housegate1m --from-records

The sections run in the order their runs must be trained in. From scratch, each trains its runs
under its log root (``runs/...``, git-ignored), one ``reproduce_paper.py`` call per group of
methods and seeds it was made of (a finished run is reused, so a section that reports earlier
sections' runs trains only its new ones), then rewrites its block from every run it reports.
That is 150 runs of 300k-1M frames, about 165 core-hours on this project's CPU machines by the run
times LOG.md reports (an estimate, not a measured rerun). The runs
are made with the code checked out, so where the code has changed since a section was written
(LOG.md names the changes) its figures come out as new samples, not copies; the prose around
the blocks is written by hand from them.

``--from-records`` rewrites the blocks of the sections whose runs are archived under
``docs/results/runs/`` (sections 14 on) from those records, in minutes, and lists the sections it
cannot (their runs are gone with their machines).
"""

from __future__ import annotations

import argparse
import dataclasses
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "reproduce_paper.py"

ALL_METHODS = ("paac", "unreal", "a2c_vn", "ours", "ours_no_att", "ours_no_att_dyn")
MAIN_METHODS = ALL_METHODS[:4]
"""The paper's four methods, without the ablations."""
HOUSE_READINGS = ("--late-frames", "100000", "--success-thresholds", "0.8", "0.3", "0.2", "--threshold-window", "500")
HOUSE_TAU05 = ("--envs", "VisNav-House-v0", "--frames", "300000", "--curriculum", "0.05", "200000",
               "--wrong-terminate-reward", "0", *HOUSE_READINGS)
HOUSE_GATE = ("--envs", "VisNav-House-v0", "--gated-curriculum", "0.05", "0.05", "0.3", "--wrong-terminate-reward", "0")
HOUSE_GATE_1M = (*HOUSE_GATE, "--frames", "1000000", *HOUSE_READINGS)
CHECKPOINTS = ("--checkpoint-frames", "100000", "--checkpoint-eval", "200", "0.05")


def house_tau05_throughout(frames: int) -> tuple[str, ...]:
    """VisNav-House-v0 with tau held at 0.05 for all ``frames``, with the house readings and checkpoints."""
    return ("--envs", "VisNav-House-v0", "--frames", str(frames), "--curriculum", "0.05", str(frames),
            *HOUSE_READINGS, *CHECKPOINTS)


HOUSE_TAU05_1M_ANY_WRONG = house_tau05_throughout(1_000_000)
HOUSE_TAU05_1M = (*HOUSE_TAU05_1M_ANY_WRONG, "--wrong-terminate-reward", "0")
HOUSE_TAU05_1M_WRONG_COST = (*HOUSE_TAU05_1M_ANY_WRONG, "--wrong-terminate-reward", "-0.02")
HOUSE_TAU05_1M_LR_DECAY = (*HOUSE_TAU05_1M, "--hyperparams", "learning_rate_decay_frames:1e6")
HOUSE_TAU05_1M_ENTROPY = (*HOUSE_TAU05_1M, "--hyperparams", "ent_coef:0.01")
HOUSE_TAU05_1M_DEPTH = (*HOUSE_TAU05_1M, "--hyperparams", "aux_weights:{'depth_prediction': 0.2}")


def ours_attention_reconstruction(weight: str) -> tuple[str, ...]:
    """HOUSE_TAU05_1M with Ours' ``attention_reconstruction`` weight (Table 1: 0.01) at ``weight``."""
    return (*HOUSE_TAU05_1M, "--method-hyperparams", "ours", f"aux_weights:{{'attention_reconstruction': {weight}}}")


HOUSE_TAU05_1M_OURS_RECONSTRUCTION = ours_attention_reconstruction("0.1")
HOUSE_TAU05_1M_RECONSTRUCTION = (*HOUSE_TAU05_1M_OURS_RECONSTRUCTION,
                                 "--method-hyperparams", "a2c_vn", "aux_weights:{'reconstruction': 1.0}")
HOUSE_TAU05_300K_128PX = (*house_tau05_throughout(300_000), "--wrong-terminate-reward", "0", "--resolution", "128")


def real_tau01_throughout(frames: int) -> tuple[str, ...]:
    """VisNav-Real-v0 with tau held at 0.1 for all ``frames``, A2C-VN's reward, checkpoints read at tau 0.1."""
    return ("--envs", "VisNav-Real-v0", "--frames", str(frames), "--curriculum", "0.1", str(frames),
            "--wrong-terminate-reward", "0", "--late-frames", "100000", "--success-thresholds", "0.8", "0.5", "0.3",
            "--threshold-window", "500", "--checkpoint-frames", "100000", "--checkpoint-eval", "200", "0.1")


def real_tau01_distinct(frames: int) -> tuple[str, ...]:
    """:func:`real_tau01_throughout` with the distinct goals only."""
    return (*real_tau01_throughout(frames), "--distinct-goals")


REAL_TAU01_1M = real_tau01_throughout(1_000_000)
REAL_TAU01_500K_DISTINCT_GOALS = real_tau01_distinct(500_000)
REAL_TAU01_500K_DISTINCT_NO_AUGMENTATION = (*REAL_TAU01_500K_DISTINCT_GOALS, "--no-augmentation")
REAL_TAU01_500K_DISTINCT_WIDE = (*REAL_TAU01_500K_DISTINCT_GOALS, "--hyperparams",
                                 "policy_kwargs:{'features_extractor_kwargs': {'first_conv_channels': 32, 'conv_channels': 64}}")
REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION = (*real_tau01_distinct(1_000_000), "--no-augmentation")
REAL_TAU01_300K_CROP_ONLY = (*real_tau01_distinct(300_000), "--augmentation", "contrast:(1, 1)", "brightness:(1, 1)",
                             "max_noise_std:0")
REAL_TAU01_300K_PHOTOMETRIC_ONLY = (*real_tau01_distinct(300_000), "--augmentation", "max_crop:0")
REAL_TAU01_1M_PHOTOMETRIC_ONLY = (*real_tau01_distinct(1_000_000), "--augmentation", "max_crop:0")
REAL_FROM_COLLAPSE = (*real_tau01_distinct(300_000), "--no-augmentation",
                      "--fine-tune", "tau0.1-wrong0-distinct-noaug", "1000000")
"""300k frames more of REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION's runs, the same settings."""
REAL_FROM_COLLAPSE_BLOCKED_MOVE_COST = (*REAL_FROM_COLLAPSE, "--collision-reward", "-0.01")
REAL_TAU01_1M_BLOCKED_MOVE_COST = (*REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, "--collision-reward", "-0.01")
"""REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION with A2C-VN's -0.01 per blocked move from the first frame."""
REAL_TAU01_1M_HALF_RATE = (*REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, "--hyperparams", "learning_rate:0.00035")
"""REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION at half Table 1's learning rate (7e-4)."""


def attention_scale(reduction: str) -> tuple[str, ...]:
    """REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION for Ours (docs/FIDELITY.md's presets) with Eq. 8's norms
    taken as ``reduction`` ("sum": the paper's; "mean": sb3-aux's before) and the gradient shares on
    the shared first conv logged every 100 updates."""
    return (*REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, "--method-hyperparams", "ours",
            f"aux_options:{{'attention_reconstruction': {{'reduction': '{reduction}'}}}}", "gradient_share_interval:100")


def real_gate_fine_tune(start: float, source_suffix: str, source_frames: int, augmented: bool = False,
                        label: str | None = None, checkpoint_episodes: int = 200) -> tuple[str, ...]:
    """500k frames on VisNav-Real-v0 (distinct goals, A2C-VN's reward; images as stored unless ``augmented``,
    then with A2C-VN's augmentation) under a success gate from tau ``start`` (up 0.1 at a training SR of
    0.7), each run fine-tuning its method's ``<method>-<source_suffix>`` run of ``source_frames`` (its runs
    labelled ``...-from_<label>`` where ``label`` is given); checkpoints read at full difficulty on
    ``checkpoint_episodes`` episodes."""
    images = () if augmented else ("--no-augmentation",)
    named = ("--fine-tune-label", label) if label else ()
    return ("--envs", "VisNav-Real-v0", "--frames", "500000", "--gated-curriculum", f"{start:g}", "0.1", "0.7",
            "--wrong-terminate-reward", "0", "--distinct-goals", *images,
            "--fine-tune", source_suffix, str(source_frames), *named, "--late-frames", "100000",
            "--success-thresholds", "0.8", "0.5", "0.3", "--checkpoint-frames", "100000", "--checkpoint-eval",
            str(checkpoint_episodes), "1.0")


REAL_GATE_AFTER_NO_AUGMENTATION_1M = real_gate_fine_tune(0.2, "tau0.1-wrong0-distinct-noaug", 1_000_000)
REAL_GATE_FIRST_SUFFIX = "gate0.2s0.1t0.7-wrong0-distinct-noaug-from_tau0.1-wrong0-distinct-noaug_1000000"
REAL_GATE_ON_FROM_TAU06 = real_gate_fine_tune(0.6, REAL_GATE_FIRST_SUFFIX, 500_000)
REAL_GATE_SECOND_SUFFIX = f"gate0.6s0.1t0.7-wrong0-distinct-noaug-from_{REAL_GATE_FIRST_SUFFIX}_500000"
REAL_GATE_AT_TAU1 = real_gate_fine_tune(1.0, REAL_GATE_SECOND_SUFFIX, 500_000)
REAL_GATE_AT_TAU1_READ_AUGMENTED = (*REAL_GATE_AT_TAU1, "--robustness-eval", "augment:True")
REAL_GATE_AUGMENTED_AFTER_PHOTOMETRIC_ONLY_1M = real_gate_fine_tune(0.2, "tau0.1-wrong0-distinct-aug_max_crop0", 1_000_000,
                                                                    augmented=True)
REAL_GATE_THIRD_SUFFIX = f"gate1s0.1t0.7-wrong0-distinct-noaug-from_{REAL_GATE_SECOND_SUFFIX}_500000"
REAL_AUGMENTED_AT_TAU1 = real_gate_fine_tune(1.0, REAL_GATE_THIRD_SUFFIX, 500_000, augmented=True)
REAL_AUGMENTED_SUFFIX = f"gate1s0.1t0.7-wrong0-distinct-from_{REAL_GATE_THIRD_SUFFIX}_500000"
REAL_AUGMENTED_ON_AT_TAU1 = real_gate_fine_tune(1.0, REAL_AUGMENTED_SUFFIX, 500_000, augmented=True, label="section51")


def real_half_rate_fine_tune(source_suffix: str, label: str | None = None,
                             checkpoint_episodes: int = 200) -> tuple[str, ...]:
    """:func:`real_gate_fine_tune` at tau 1 on augmented images, at half Table 1's learning rate (7e-4)."""
    return (*real_gate_fine_tune(1.0, source_suffix, 500_000, augmented=True, label=label,
                                 checkpoint_episodes=checkpoint_episodes), "--hyperparams", "learning_rate:3.5e-4")


REAL_HALF_RATE_SUFFIX = "gate1s0.1t0.7-learning_rate0.00035-wrong0-distinct-from_section51"
REAL_HALF_RATE_FROM_SECTION51 = real_half_rate_fine_tune(REAL_AUGMENTED_SUFFIX, "section51")
REAL_HALF_RATE_ON = real_half_rate_fine_tune(REAL_HALF_RATE_SUFFIX)
# Their checkpoints read again on 1,000 episodes each, in blocks of the checkpoint tables alone.
REAL_HALF_RATE_FROM_SECTION51_CKPT1000 = (
    *real_half_rate_fine_tune(REAL_AUGMENTED_SUFFIX, "section51", checkpoint_episodes=1000), "--checkpoints-only")
REAL_HALF_RATE_ON_CKPT1000 = (*real_half_rate_fine_tune(REAL_HALF_RATE_SUFFIX, checkpoint_episodes=1000),
                              "--checkpoints-only")


@dataclasses.dataclass(frozen=True)
class Section:
    """One generated block of docs/LOG.md and the runs behind it."""

    name: str
    """``--section``: the block's marker."""
    log_root: str
    """Where its runs are trained."""
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    args: tuple[str, ...]
    """Every other ``reproduce_paper.py`` flag of its commands."""
    records: str | None = None
    """The log root of its runs' archived records, if they were kept."""
    groups: tuple[tuple[tuple[str, ...], tuple[int, ...]], ...] = ()
    """(methods, seeds) of each training command, where the block reports fewer runs than every
    method with every seed; none: one command trains them all."""
    rereads: bool = False
    """Its runs are an earlier section's, read again: it trains nothing, from scratch too."""

    def commands(self, from_records: bool) -> list[list[str]]:
        """The ``reproduce_paper.py`` argument lists that rewrite this block."""
        report = ["--methods", *self.methods, "--seeds", *map(str, self.seeds), *self.args, "--section", self.name]
        if from_records or self.rereads:
            return [["--log-root", self.records if from_records else self.log_root, *report, "--report-only"]]
        trainings = [["--log-root", self.log_root, "--methods", *methods, "--seeds", *map(str, seeds), *self.args,
                      "--section", self.name]
                     for methods, seeds in self.groups]
        return [*trainings, ["--log-root", self.log_root, *report, *(["--report-only"] if trainings else [])]]


def real_tau01_section(name: str, args: tuple[str, ...], seeds: tuple[int, ...] = (1,),
                       groups: tuple[tuple[tuple[str, ...], tuple[int, ...]], ...] = (),
                       rereads: bool = False, methods: tuple[str, ...] = ("ours", "a2c_vn")) -> Section:
    """A section of runs on the dataset under ``runs/real-tau01`` (by default Ours' and A2C-VN's),
    archived beside each other."""
    return Section(name, "runs/real-tau01", methods, seeds, args, records="docs/results/runs/real-tau01",
                   groups=groups, rereads=rereads)


def one_run_each(methods: tuple[str, ...], seeds: tuple[int, ...]) -> tuple[tuple[tuple[str, ...], tuple[int, ...]], ...]:
    """Groups that train a method and seed per command, seed by seed."""
    return tuple(((method,), (seed,)) for seed in seeds for method in methods)


SECOND_SEEDS_APART = one_run_each(("ours", "a2c_vn"), (2,))
"""Groups of a section whose seeds 2 were trained a method at a time, beside its seeds 1."""

SECTIONS = (
    Section("paper", "runs/paper", ("paac", "ours"), (1,), ("--envs", "VisNav-Real-v0")),
    Section("curriculum", "runs/investigate", ("paac", "ours"), (1,),
            ("--envs", "VisNav-Real-v0", "--curriculum", "0.1", "200000")),
    Section("wrong0", "runs/investigate", ALL_METHODS, (1, 2),
            ("--envs", "VisNav-Real-v0", "--curriculum", "0.1", "200000", "--wrong-terminate-reward", "0")),
    Section("gate", "runs/investigate", ("paac",), (1,),
            ("--envs", "VisNav-Real-v0", "--gated-curriculum", "0.1", "0.1", "0.4", "--wrong-terminate-reward", "0")),
    Section("house", "runs/house", MAIN_METHODS, (1,),
            ("--envs", "VisNav-House-v0", "--frames", "300000", "--curriculum", "0.1", "200000",
             "--wrong-terminate-reward", "0", "--late-frames", "100000")),
    # Reported when seed 1 and PAAC's seed 2 had finished; section 14 adds the other seeds 2.
    Section("house05", "runs/house", ALL_METHODS, (1, 2), HOUSE_TAU05, groups=((ALL_METHODS, (1,)), (("paac",), (2,)))),
    Section("house05s2", "runs/house", ALL_METHODS, (2,), HOUSE_TAU05, records="docs/results/runs/house"),
    Section("housegate", "runs/house", ("ours", "unreal"), (1, 2),
            (*HOUSE_GATE, "--frames", "300000", *HOUSE_READINGS), records="docs/results/runs/house"),
    Section("housegate-ckpt", "runs/house", ("a2c_vn",), (1,),
            (*HOUSE_GATE, "--frames", "300000", "--eval-episodes", "200", "--late-frames", "50000",
             "--success-thresholds", "0.8", "0.5", "0.3", "--threshold-window", "500", "--checkpoint-frames", "50000",
             "--checkpoint-eval", "200", "0.05"),
            records="docs/results/runs/house-ckpt"),
    # Before section 16: its block reports these seed-2 runs, which replaced its own (made without checkpoints).
    Section("housegate1m-ckpt", "runs/house", ("unreal", "a2c_vn"), (2,), (*HOUSE_GATE_1M, *CHECKPOINTS),
            records="docs/results/runs/house"),
    Section("housegate1m", "runs/house", ("ours", "unreal", "a2c_vn"), (1, 2), HOUSE_GATE_1M,
            records="docs/results/runs/house"),
    # After the leak fix (section 18): a log root of their own, apart from the earlier runs of the same settings.
    Section("housegate1m-fix", "runs/house-fix", ("ours", "paac"), (2,), (*HOUSE_GATE_1M, *CHECKPOINTS),
            records="docs/results/runs/house-fix"),
    Section("housegate1m-fix2", "runs/house-fix", ("ours", "paac", "ours_no_att"), (1, 2),
            (*HOUSE_GATE_1M, *CHECKPOINTS),
            records="docs/results/runs/house-fix",
            groups=((("ours", "paac"), (2,)), (("paac",), (1,)), (("ours_no_att",), (2,)))),
    # After the normals fix (section 19): new samples of the renders, so a log root of their own again.
    Section("housegate1m-fix3", "runs/house2", ("ours_no_att_dyn",), (1, 2), (*HOUSE_GATE_1M, *CHECKPOINTS),
            records="docs/results/runs/house-fix2"),
    # Reports section 21's runs beside its own.
    Section("housegate1m-fix4", "runs/house2", ("ours_no_att", "ours_no_att_dyn"), (1, 2),
            (*HOUSE_GATE_1M, *CHECKPOINTS), records="docs/results/runs/house-fix2",
            groups=((("ours_no_att",), (1, 2)),)),
    # Tau held at 0.05 for the whole run, so that the training SR is at one difficulty throughout.
    Section("housetau05-1m", "runs/house-tau05", ("ours", "a2c_vn"), (1,), HOUSE_TAU05_1M,
            records="docs/results/runs/house-tau05"),
    # The same, with the learning rate decaying to 0 over the 1M frames instead of over the paper's 4e7.
    Section("housetau05-1m-lrdecay", "runs/house-tau05", ("ours", "a2c_vn"), (1,), HOUSE_TAU05_1M_LR_DECAY,
            records="docs/results/runs/house-tau05"),
    # The same as housetau05-1m, with ten times Table 1's entropy weight.
    Section("housetau05-1m-ent01", "runs/house-tau05", ("ours", "a2c_vn"), (1,), HOUSE_TAU05_1M_ENTROPY,
            records="docs/results/runs/house-tau05"),
    # The same as housetau05-1m, with ten times Table 1's depth-prediction weight.
    Section("housetau05-1m-depth02", "runs/house-tau05", ("ours", "a2c_vn"), (1,), HOUSE_TAU05_1M_DEPTH,
            records="docs/results/runs/house-tau05"),
    # Its second seeds, reported beside section 26's.
    Section("housetau05-1m-depth02s2", "runs/house-tau05", ("ours", "a2c_vn"), (1, 2), HOUSE_TAU05_1M_DEPTH,
            records="docs/results/runs/house-tau05", groups=((("ours", "a2c_vn"), (2,)),)),
    # Section 23's second seeds, reported beside its first.
    Section("housetau05-1m-s2", "runs/house-tau05", ("ours", "a2c_vn"), (1, 2), HOUSE_TAU05_1M,
            records="docs/results/runs/house-tau05", groups=((("ours", "a2c_vn"), (2,)),)),
    # The same as housetau05-1m, with a small cost for a terminate away from the goal.
    Section("housetau05-1m-wrong002", "runs/house-tau05", ("ours", "a2c_vn"), (1,), HOUSE_TAU05_1M_WRONG_COST,
            records="docs/results/runs/house-tau05"),
    # The same as housetau05-1m, with ten times each method's weight of reconstructing the goal's view.
    Section("housetau05-1m-recon", "runs/house-tau05", ("ours", "a2c_vn"), (1,), HOUSE_TAU05_1M_RECONSTRUCTION,
            records="docs/results/runs/house-tau05"),
    # 128x128 images instead of 84x84, for the first 300k frames of housetau05-1m.
    Section("housetau05-300k-res128", "runs/house-tau05", ("ours",), (1,), HOUSE_TAU05_300K_128PX,
            records="docs/results/runs/house-tau05"),
    # Ours' second seed of housetau05-1m-recon, beside its first (A2C-VN's first fell below its baseline).
    Section("housetau05-1m-recon-s2", "runs/house-tau05", ("ours",), (1, 2), HOUSE_TAU05_1M_OURS_RECONSTRUCTION,
            records="docs/results/runs/house-tau05", groups=((("ours",), (2,)),)),
    # Thirty times Ours' attention-reconstruction weight, seed 1: the dose response of housetau05-1m-recon's lever.
    Section("housetau05-1m-recon03", "runs/house-tau05", ("ours",), (1,), ours_attention_reconstruction("0.3"),
            records="docs/results/runs/house-tau05"),
    # Ours' seed 1 under the gate after the normals fix, reported beside both ablations' runs of sections 21-22
    # (its seed 2, in the same records, is housegate1m-fix6's).
    Section("housegate1m-fix5", "runs/house2", ("ours", "ours_no_att", "ours_no_att_dyn"), (1, 2),
            (*HOUSE_GATE_1M, *CHECKPOINTS, "--method-seeds", "ours", "1"), records="docs/results/runs/house-fix2",
            groups=((("ours",), (1,)),)),
    # housetau05-1m-recon03's second seed, beside its first.
    Section("housetau05-1m-recon03-s2", "runs/house-tau05", ("ours",), (1, 2), ours_attention_reconstruction("0.3"),
            records="docs/results/runs/house-tau05", groups=((("ours",), (2,)),)),
    # Ours' seed 2 under the gate after the normals fix: all three methods of the ablation with two seeds on one code.
    Section("housegate1m-fix6", "runs/house2", ("ours", "ours_no_att", "ours_no_att_dyn"), (1, 2),
            (*HOUSE_GATE_1M, *CHECKPOINTS), records="docs/results/runs/house-fix2", groups=((("ours",), (2,)),)),
    # Third seeds of Ours at Table 1's attention-reconstruction weight and at ten times it, beside their first two.
    Section("housetau05-1m-recon-s3", "runs/house-tau05", ("ours",), (1, 2, 3), HOUSE_TAU05_1M_OURS_RECONSTRUCTION,
            records="docs/results/runs/house-tau05", groups=((("ours",), (3,)),)),
    Section("housetau05-1m-s3", "runs/house-tau05", ("ours",), (1, 2, 3), HOUSE_TAU05_1M,
            records="docs/results/runs/house-tau05", groups=((("ours",), (3,)),)),
    real_tau01_section("realtau01-1m", REAL_TAU01_1M),
    real_tau01_section("realtau01-distinct", REAL_TAU01_500K_DISTINCT_GOALS),
    # realtau01-distinct with convs twice as wide (Nature-CNN-like 32 / 64 / 64 channels).
    real_tau01_section("realtau01-wide", REAL_TAU01_500K_DISTINCT_WIDE),
    # realtau01-distinct's second seeds, beside its first.
    real_tau01_section("realtau01-distinct-s2", REAL_TAU01_500K_DISTINCT_GOALS, seeds=(1, 2),
                       groups=((("a2c_vn",), (2,)), (("ours",), (2,)))),
    # realtau01-distinct with the stored images shown as captured, for training and evaluation.
    real_tau01_section("realtau01-noaug", REAL_TAU01_500K_DISTINCT_NO_AUGMENTATION),
    # realtau01-distinct for 300k frames with half of the augmentation: the crop alone, then the rest alone;
    # A2C-VN's runs first, then Ours'.
    real_tau01_section("realtau01-croponly", REAL_TAU01_300K_CROP_ONLY, groups=((("a2c_vn",), (1,)), (("ours",), (1,)))),
    real_tau01_section("realtau01-photoonly", REAL_TAU01_300K_PHOTOMETRIC_ONLY,
                       groups=((("a2c_vn",), (1,)), (("ours",), (1,)))),
    # realtau01-noaug to 1M frames (its first 500k frames replay realtau01-noaug's runs exactly).
    real_tau01_section("realtau01-noaug-1m", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION),
    # realtau01-photoonly to 1M frames (its first 300k frames replay realtau01-photoonly's runs exactly).
    real_tau01_section("realtau01-photoonly-1m", REAL_TAU01_1M_PHOTOMETRIC_ONLY),
    # realtau01-noaug-1m's models fine-tuned for 500k frames under a success gate from tau 0.2, read at full difficulty.
    real_tau01_section("realtau01-noaug-1m-gate", REAL_GATE_AFTER_NO_AUGMENTATION_1M),
    # realtau01-noaug-1m-gate's runs on for 500k frames under the same gate, from tau 0.6.
    real_tau01_section("realtau01-noaug-1m-gate2", REAL_GATE_ON_FROM_TAU06),
    # realtau01-noaug-1m-gate2's runs on for 500k frames at tau 1 (the gate starts at its end), their final
    # models also read on A2C-VN's augmented images.
    real_tau01_section("realtau01-noaug-1m-gate3", REAL_GATE_AT_TAU1_READ_AUGMENTED),
    # realtau01-photoonly-1m's models fine-tuned for 500k frames on augmented images under the gate from tau 0.2.
    real_tau01_section("realtau01-photoonly-1m-gate-aug", REAL_GATE_AUGMENTED_AFTER_PHOTOMETRIC_ONLY_1M),
    # realtau01-noaug-1m-gate3's models on for 500k frames at tau 1 on augmented images.
    real_tau01_section("realtau01-noaug-1m-gate3-aug", REAL_AUGMENTED_AT_TAU1),
    # realtau01-noaug-1m-gate3-aug's runs on for 500k frames at tau 1 on augmented images.
    real_tau01_section("realtau01-noaug-1m-gate3-aug2", REAL_AUGMENTED_ON_AT_TAU1),
    # The same 500k frames from the same models at half Table 1's learning rate.
    real_tau01_section("realtau01-noaug-1m-gate3-aug2-lr", REAL_HALF_RATE_FROM_SECTION51),
    # realtau01-noaug-1m-gate3-aug2-lr's runs on for 500k frames, the same settings.
    real_tau01_section("realtau01-noaug-1m-gate3-aug3-lr", REAL_HALF_RATE_ON),
    # The checkpoints of the last two, read on 1,000 episodes each.
    real_tau01_section("realtau01-noaug-1m-gate3-aug2-lr-ckpt1000", REAL_HALF_RATE_FROM_SECTION51_CKPT1000, rereads=True),
    real_tau01_section("realtau01-noaug-1m-gate3-aug3-lr-ckpt1000", REAL_HALF_RATE_ON_CKPT1000, rereads=True),
    # Second seeds of that chain, each step reported beside its first seed.
    real_tau01_section("realtau01-noaug-1m-s2", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, seeds=(1, 2),
                       groups=SECOND_SEEDS_APART),
    real_tau01_section("realtau01-noaug-1m-gate-s2", REAL_GATE_AFTER_NO_AUGMENTATION_1M, seeds=(1, 2),
                       groups=SECOND_SEEDS_APART),
    real_tau01_section("realtau01-noaug-1m-gate2-s2", REAL_GATE_ON_FROM_TAU06, seeds=(1, 2), groups=SECOND_SEEDS_APART),
    real_tau01_section("realtau01-noaug-1m-gate3-s2", REAL_GATE_AT_TAU1_READ_AUGMENTED, seeds=(1, 2),
                       groups=SECOND_SEEDS_APART),
    real_tau01_section("realtau01-noaug-1m-gate3-aug-s2", REAL_AUGMENTED_AT_TAU1, seeds=(1, 2), groups=SECOND_SEEDS_APART),
    real_tau01_section("realtau01-noaug-1m-gate3-aug2-lr-s2", REAL_HALF_RATE_FROM_SECTION51, seeds=(1, 2),
                       groups=SECOND_SEEDS_APART),
    real_tau01_section("realtau01-noaug-1m-gate3-aug3-lr-s2", REAL_HALF_RATE_ON, seeds=(1, 2), groups=SECOND_SEEDS_APART),
    # The 1,000-episode readings of the half-learning-rate runs, both seeds.
    real_tau01_section("realtau01-noaug-1m-gate3-aug2-lr-ckpt1000-s2", REAL_HALF_RATE_FROM_SECTION51_CKPT1000,
                       seeds=(1, 2), rereads=True),
    real_tau01_section("realtau01-noaug-1m-gate3-aug3-lr-ckpt1000-s2", REAL_HALF_RATE_ON_CKPT1000, seeds=(1, 2),
                       rereads=True),
    # realtau01-noaug-1m's command for PAAC and UNREAL, a method and seed at a time, reported beside
    # Ours' and A2C-VN's two seeds of it: frames to 0.8 for the four main methods in one setting.
    real_tau01_section("realtau01-noaug-1m-four", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, seeds=(1, 2),
                       methods=MAIN_METHODS, groups=one_run_each(("paac", "unreal"), (1, 2))),
    # Third seeds of realtau01-noaug-1m-four, a method at a time, reported beside its first two.
    real_tau01_section("realtau01-noaug-1m-four-s3", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, seeds=(1, 2, 3),
                       methods=MAIN_METHODS, groups=one_run_each(MAIN_METHODS, (3,))),
    # Fourth seeds of the same, a method at a time, reported beside the first three.
    real_tau01_section("realtau01-noaug-1m-four-s4", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, seeds=(1, 2, 3, 4),
                       methods=MAIN_METHODS, groups=one_run_each(MAIN_METHODS, (4,))),
    # PAAC's seed 4 of realtau01-noaug-1m-four-s4, which stopped terminating, on for 300k frames with
    # A2C-VN's -0.01 per blocked move, and without it.
    real_tau01_section("realtau01-paac-s4-collide", REAL_FROM_COLLAPSE_BLOCKED_MOVE_COST, seeds=(4,),
                       methods=("paac",)),
    real_tau01_section("realtau01-paac-s4-nocollide", REAL_FROM_COLLAPSE, seeds=(4,), methods=("paac",)),
    # Fifth seeds of realtau01-noaug-1m-four for UNREAL, A2C-VN and Ours, a method at a time, reported
    # beside their first four (PAAC's seed 5 is the next Section's).
    real_tau01_section("realtau01-noaug-1m-four-s5", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, seeds=(1, 2, 3, 4, 5),
                       methods=MAIN_METHODS[1:], groups=one_run_each(MAIN_METHODS[1:], (5,))),
    # PAAC's seed 5, reported beside the other methods' five seeds.
    real_tau01_section("realtau01-noaug-1m-four-s5-paac", REAL_TAU01_1M_DISTINCT_NO_AUGMENTATION, seeds=(1, 2, 3, 4, 5),
                       methods=MAIN_METHODS, groups=one_run_each(("paac",), (5,))),
    # The blocked-move cost from the first frame, seed 4: does it prevent PAAC's collapse (realtau01-paac-s4-collide
    # recovered from it), and what does it do to A2C-VN's and Ours' frames to 0.8?
    real_tau01_section("realtau01-collide-s4", REAL_TAU01_1M_BLOCKED_MOVE_COST, seeds=(4,),
                       methods=("paac", "a2c_vn", "ours"), groups=one_run_each(("paac", "a2c_vn", "ours"), (4,))),
    # PAAC at half the learning rate on the two seeds that collapsed at 700k-750k frames.
    real_tau01_section("realtau01-paac-halflr", REAL_TAU01_1M_HALF_RATE, seeds=(4, 5), methods=("paac",),
                       groups=one_run_each(("paac",), (4, 5))),
    # Issue 51: Eq. 8's two scales on today's Ours, a seed of each at a time.
    *(Section(f"fidelity-scale-{reduction}", "runs/fidelity", ("ours",), (1, 2, 3), attention_scale(reduction),
              records="docs/results/runs/fidelity", groups=one_run_each(("ours",), (1, 2, 3)))
      for reduction in ("sum", "mean")),
    # Issue 51's ablation on the same setting: Ours with the means (its seeds 1-3 are fidelity-scale-mean's),
    # w/o Att and w/o Att&Dyn, five seeds each, a method and seed at a time.
    Section("fidelity-ablation", "runs/fidelity", ("ours", "ours_no_att", "ours_no_att_dyn"), (1, 2, 3, 4, 5),
            attention_scale("mean"), records="docs/results/runs/fidelity",
            groups=one_run_each(("ours", "ours_no_att", "ours_no_att_dyn"), (1, 2, 3, 4, 5))),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    names = [section.name for section in SECTIONS]
    parser.add_argument("--sections", nargs="+", choices=names, help="the blocks to rewrite, in this script's "
                        "order whatever the order given (default: all)")
    parser.add_argument("--from-records", action="store_true",
                        help="rewrite the sections with archived records from them, without training")
    parser.add_argument("--results", type=Path, default=ROOT / "docs" / "LOG.md",
                        help="the results file (its figures go to results/ beside it)")
    args = parser.parse_args()
    chosen = [section for section in SECTIONS if args.sections is None or section.name in args.sections]
    if args.from_records:
        unarchived = [section.name for section in chosen if section.records is None]
        if unarchived and args.sections is not None:
            parser.error(f"no records of {', '.join(unarchived)}: their runs are gone; leave out --from-records "
                         "to retrain them")
        if unarchived:
            print(f"no records of {', '.join(unarchived)} (their runs are gone): left as they are")
        chosen = [section for section in chosen if section.records is not None]
    for section in chosen:
        for command in section.commands(args.from_records):
            argv = [sys.executable, str(SCRIPT), *command, "--results", str(args.results)]
            print("+", " ".join(argv[1:]), flush=True)
            subprocess.run(argv, cwd=ROOT, check=True)


if __name__ == "__main__":
    main()
