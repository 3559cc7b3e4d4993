"""`demcal sample | aggregate | gl-update | gl-summary | gl-candidates`: sampling, AoR tables
and the GrainLearning filter.

Each command parses its options, calls one stage function of `demcal.calibrate.stages` (which
checks every input: one-line ConfigError naming the option, the value and what is allowed) and
writes the outputs atomically. Option defaults come from the config schema.
"""

from __future__ import annotations

import argparse

from demcal import schemas
from demcal.calibrate import stages
from demcal.calibrate.grainlearning import PROPOSAL_CORRECTIONS, FilterSettings
from demcal.calibrate.sampling import METHODS, write_sample_file
from demcal.io import write_json_atomic, write_text_atomic
from demcal.materials.measurements import OBSERVABLES, PRIMARY
from demcal.tables import write_table

GL = schemas.defaults("grainlearning")
SURROGATE = schemas.defaults("surrogate")


def option(key: str) -> str:
    """The command-line spelling of a stage parameter: n_next -> --n-next."""
    return "/".join("--" + part.replace("_", "-") for part in key.split("/"))


CHECKS = stages.Checks("<command line>", option)


def cmd_sample(args) -> int:
    values = stages.sample(
        args.material,
        args.attempt,
        args.surrogate_ranges,
        args.method,
        args.n,
        args.seed,
        args.scramble,
        CHECKS,
    )
    write_sample_file(args.out, values, args.packing_seed)
    return 0


def cmd_aggregate(args) -> int:
    write_table(args.out, stages.aggregate_runs(args.samples, args.results, args.out))
    return 0


def cmd_gl_update(args) -> int:
    settings = CHECKS.settings({key: getattr(args, key) for key in FilterSettings.SCHEMA_KEYS})
    out = stages.gl_update(
        args.material,
        args.attempt,
        args.iteration,
        args.tables,
        args.previous_state,
        settings,
        args.n_next,
        args.seed,
        args.packing_seed,
        args.out_samples,
        target=args.target,
        scale_correction=args.scale_correction,
        checks=CHECKS,
        observables=args.observables,
    )
    write_sample_file(args.out_samples, out.next_samples, args.packing_seed)
    write_json_atomic(args.out_state, out.state)
    if args.out_table is not None:
        write_text_atomic(args.out_table, out.weighted_table.to_csv(index=False))
    return 0


def cmd_gl_summary(args) -> int:
    summary, markdown = stages.gl_summary(
        args.material,
        args.attempt,
        args.states,
        args.tables,
        args.tolerance,
        args.min_distance,
        target=args.target,
        scale_correction=args.scale_correction,
        checks=CHECKS,
    )
    write_json_atomic(args.out_json, summary)
    write_text_atomic(args.out_md, markdown)
    return 0


def cmd_gl_candidates(args) -> int:
    selection = stages.gl_candidates(
        args.material,
        args.attempt,
        args.tables,
        args.k,
        args.tolerance,
        args.min_distance,
        args.replicates,
        args.packing_seed,
        target=args.target,
        scale_correction=args.scale_correction,
        checks=CHECKS,
        observables=args.observables,
    )
    write_text_atomic(args.out_candidates, selection.candidates.to_csv(index=False))
    write_text_atomic(args.out_samples, selection.samples.to_csv(index=False))
    write_json_atomic(args.out_json, selection.info)
    return 0


def _target_options(p: argparse.ArgumentParser) -> None:
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--target",
        type=float,
        default=None,
        metavar="DEG",
        help="AoR to calibrate against (default: the material's measured_aor)",
    )
    which.add_argument(
        "--scale-correction",
        type=float,
        default=None,
        metavar="DEG",
        help="target = measured_aor + DEG (e.g. the heap-scale shift); recorded as "
        "scale_correction = target - measured_aor either way",
    )


def observables_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--observables",
        nargs="+",
        default=None,
        metavar="NAME",
        help=f"table columns to calibrate on, each measured in the material file "
        f"(of {', '.join(OBSERVABLES)}; default: {PRIMARY} alone); weighted by the material's "
        "weights, a sample with any failed test gets no weight",
    )


def _defaulted(p: argparse.ArgumentParser, name: str, kind: type, default, helptext: str) -> None:
    p.add_argument(name, type=kind, default=default, help=f"{helptext} (default: %(default)s)")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the sampling and GrainLearning subcommands to the `demcal` parser."""
    p = subparsers.add_parser(
        "sample",
        help="write a sample file over a material's ranges (shaped by its priors: an attempt's "
        "samples follow them, the surrogate design holds only the fixed ones)",
    )
    p.add_argument("--material", required=True)
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--attempt", help="name of a calibration attempt of the material")
    which.add_argument(
        "--surrogate-ranges", action="store_true", help="use the material's surrogate_ranges"
    )
    p.add_argument("--method", required=True, help=f"one of {', '.join(METHODS)}")
    p.add_argument("--n", type=int, required=True, help="number of samples")
    p.add_argument("--seed", type=int, required=True, help="sampler seed")
    p.add_argument(
        "--packing-seed", type=int, required=True, help="packing seed of run 0 (run i gets P + i)"
    )
    p.add_argument("--scramble", action="store_true", help="scrambled Halton (seeded)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_sample)

    p = subparsers.add_parser("aggregate", help="join a sample file with its run results")
    p.add_argument("--samples", required=True)
    p.add_argument("--results", nargs="+", required=True, help="result files in run order")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_aggregate)

    p = subparsers.add_parser("gl-update", help="one GrainLearning iteration on table K")
    p.add_argument("--material", required=True)
    p.add_argument("--attempt", required=True)
    p.add_argument("--iteration", type=int, required=True)
    p.add_argument("--tables", nargs="+", required=True, help="tables of iterations 0..K")
    p.add_argument("--previous-state", default=None, help="state of iteration K-1 (K > 0)")
    _target_options(p)
    observables_option(p)
    _defaulted(p, "--ess-target", float, GL["ess_target"], "target effective sample size")
    _defaulted(p, "--sigma-max", float, GL["sigma_max"], "upper bound of sigma (iteration 0)")
    _defaulted(p, "--sigma-min", float, GL["sigma_min"], "lower bound of the sigma search")
    _defaulted(p, "--sigma-tol", float, GL["sigma_tol"], "converged when solved sigma < this")
    _defaulted(
        p,
        "--aor-noise",
        float,
        GL["aor_noise"],
        "seed std of the AoR in degrees: the posterior uses sigma >= (DEG / target)^2; 0 = off",
    )
    _defaulted(
        p,
        "--drum-noise",
        float,
        GL["drum_noise"],
        "seed std of the drum AoR in degrees (its floor, with --observables ... drum_aor); 0 = off",
    )
    _defaulted(p, "--max-components", int, GL["max_components"], "0 = round(N/10)")
    p.add_argument(
        "--proposal-correction",
        default=GL["proposal_correction"],
        help=f"one of {', '.join(PROPOSAL_CORRECTIONS)} (default: %(default)s)",
    )
    p.add_argument("--n-next", type=int, required=True, help="samples of iteration K+1")
    p.add_argument("--seed", type=int, required=True, help="seed of the mixture and its draws")
    p.add_argument("--packing-seed", type=int, required=True, help="packing seed of next run 0")
    p.add_argument("--out-state", required=True)
    p.add_argument("--out-samples", required=True)
    p.add_argument(
        "--out-table",
        default=None,
        help="optional: table K with its posterior weight per run (CSV)",
    )
    p.set_defaults(func=cmd_gl_update)

    p = subparsers.add_parser("gl-summary", help="best combinations and posterior of one study")
    p.add_argument("--material", required=True)
    p.add_argument("--attempt", required=True)
    p.add_argument("--states", nargs="+", required=True)
    p.add_argument("--tables", nargs="+", required=True)
    _target_options(p)
    _defaulted(p, "--tolerance", float, GL["tolerance"], "hit when |AoR - target| <= DEG")
    _defaulted(
        p,
        "--min-distance",
        float,
        SURROGATE["min_distance"],
        "distinct hits lie this far apart in the unit box of the surrogate ranges",
    )
    p.add_argument("--out-json", required=True)
    p.add_argument("--out-md", required=True)
    p.set_defaults(func=cmd_gl_summary)

    p = subparsers.add_parser(
        "gl-candidates", help="K best distinct runs of a study, to rerun with replicate seeds"
    )
    p.add_argument("--material", required=True)
    p.add_argument("--attempt", required=True)
    p.add_argument("--tables", nargs="+", required=True, help="tables of iterations 0..K")
    _target_options(p)
    observables_option(p)
    _defaulted(p, "--k", int, GL["validation_candidates"], "number of candidates")
    _defaulted(p, "--tolerance", float, GL["tolerance"], "candidate pool: |AoR - target| <= DEG")
    _defaulted(
        p,
        "--min-distance",
        float,
        SURROGATE["min_distance"],
        "candidates lie this far apart in the unit box of the surrogate ranges",
    )
    _defaulted(p, "--replicates", int, GL["validation_replicates"], "new seeds per candidate")
    p.add_argument(
        "--packing-seed", type=int, required=True, help="replicate r runs with seed P + r"
    )
    p.add_argument("--out-candidates", required=True)
    p.add_argument("--out-samples", required=True)
    p.add_argument("--out-json", required=True)
    p.set_defaults(func=cmd_gl_candidates)
