"""The workflow's plan: what each stage runs, computed from the config dict alone.

Pure functions over the validated workflow config (`config/config.yaml` with the schema's
defaults filled in): how many runs a sample set has, which tables a stage reads, which files
`rule all` asks for, and the options of every `demcal` command the rules call. The Snakemake
rules (`workflow/rules/*.smk`) call them from one-line input functions; the package never
imports Snakemake, so the plan is unit-tested without it (tests/plan/).

- `demcal.plan.sizes`: set sizes, reference round sizes, iterations and rounds run, seeds.
- `demcal.plan.targets`: the input files of the rules and the final outputs.
- `demcal.plan.options`: the command-line options, all built by `command_options`.

This layer imports only `demcal.schemas`, `demcal.parameters` and `demcal.errors`.
"""

from demcal.plan.options import command_options, option_name
from demcal.plan.sizes import (
    attempts,
    candidate_name,
    design_candidates,
    drum_on,
    final_wave,
    iterations_run,
    round_size,
    rounds_run,
    run_scale,
    set_size,
    stable_seed,
    surrogate_rounds,
    waves_run,
)
from demcal.plan.targets import final_outputs

__all__ = [
    "attempts",
    "candidate_name",
    "command_options",
    "design_candidates",
    "drum_on",
    "final_outputs",
    "final_wave",
    "iterations_run",
    "option_name",
    "round_size",
    "rounds_run",
    "run_scale",
    "set_size",
    "stable_seed",
    "surrogate_rounds",
    "waves_run",
]
