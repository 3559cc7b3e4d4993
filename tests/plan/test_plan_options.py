"""demcal.plan.options: the options of every command, against the commands of the stored
dry-run plans (tests/workflow/plans/) and the CLI's own option names."""

from __future__ import annotations

from demcal import plan
from demcal.cli.drum import SETTING_OPTIONS as DRUM_SETTINGS
from demcal.cli.heap import SETTING_OPTIONS as HEAP_SETTINGS
from demcal.cli.heap import SETTINGS
from demcal.plan import options
from demcal.surrogate.settings import CandidateSettings, NNSettings, RFSettings

#: the default run's (config/config.yaml: t_c / 10, rest checks every 500 steps)
HEAP_DEFAULT = (
    "--size-factor 8 --dt-fraction 0.1 --check-interval 500 --rest-ratio 0.01"
    " --rest-criterion elastic --solid-fraction 0.3 --measure-window 0.05 --max-sim-time 1.0"
    " --max-wall-time 1800 --max-overlap-fraction 0.75 --adhesion-mass mercurydpm"
    " --engine-target portable"
)


def test_command_options_renders_each_kind_of_value() -> None:
    assert plan.command_options({}) == ""
    assert (
        plan.command_options(
            [("--a", 1), ("--b", None), ("--c", []), ("--d", ["x", 2.5]), ("--e", True)]
        )
        == "--a 1 --d x 2.5 --e"
    )
    assert plan.command_options({"--rf-search": False}) == "--no-rf-search"


def test_option_names_are_the_clis() -> None:
    for key, (option, _, _) in SETTINGS.items():
        assert plan.option_name(key) == option
    for key, option in DRUM_SETTINGS.items():
        assert plan.option_name(key) == option


def test_heap_options_of_the_default_and_the_hertz_config(default_config) -> None:
    assert options.heap_options(default_config, "surrogate", HEAP_SETTINGS) == HEAP_DEFAULT
    reference = options.heap_options(default_config, "reference", HEAP_SETTINGS)
    assert reference == HEAP_DEFAULT.replace("--size-factor 8", "--size-factor 15")
    default_config["heap"]["contact_law"] = "hertz"
    assert options.heap_options(default_config, "gl_default", HEAP_SETTINGS) == (
        HEAP_DEFAULT.replace("--adhesion-mass", "--contact-law hertz --adhesion-mass")
    )


def test_drum_options_with_a_design_candidates_froude(design_config) -> None:
    expected = (
        "--size-factor 10.0 --fill-fraction 0.25 --froude 0.24 --dt-fraction 0.05"
        " --check-interval 1000 --rest-ratio 0.01 --rest-criterion elastic --steady-window 0.1"
        " --steady-tolerance 2.0 --measure-windows 5 --max-sim-time 10.0 --max-wall-time 3600.0"
        " --max-overlap-fraction 0.5 --adhesion-mass mercurydpm --engine-target portable"
    )
    assert options.drum_options(design_config, DRUM_SETTINGS, 0.24) == expected
    study = options.drum_options(design_config, DRUM_SETTINGS)
    assert study == expected.replace("--froude 0.24", "--froude 0.06")


def test_grainlearning_options_of_a_heap_and_drum_study(heap_drum_config, default_config) -> None:
    assert options.gl_update_options(heap_drum_config) == (
        "--ess-target 0.3 --sigma-max 1000000.0 --sigma-min 1e-12 --sigma-tol 0.001"
        " --aor-noise 0.8 --max-components 0 --proposal-correction none --n-next 12"
        " --observables heap_aor drum_aor --drum-noise 0.49"
    )
    assert options.gl_candidates_options(heap_drum_config) == (
        "--k 4 --tolerance 1.0 --min-distance 0.05 --replicates 2 --observables heap_aor drum_aor"
    )
    # the heap alone: no observables, no drum noise
    assert options.gl_candidates_options(default_config) == (
        "--k 4 --tolerance 1.0 --min-distance 0.05 --replicates 2"
    )


def test_reference_posterior_and_design_options(design_config) -> None:
    assert options.reference_candidates_options(design_config) == (
        "--calibration-scale 8 --reference-scale 15 --scale-slope 2.1 --combinations 4"
        " --required 3 --spare 1 --replicates 3 --tolerance 1.0 --scale-slope-std 1.5"
        " --min-distance 0.05"
    )
    assert options.reference_verdict_options(design_config) == (
        "--calibration-scale 8 --reference-scale 15 --required 3 --tolerance 1.0"
    )
    model = (
        "--calibration-scale 8 --reference-scale 15 --scale-slope 2.1 --scale-slope-std 1.5"
        " --points 131072"
    )
    assert options.posterior_options(design_config) == (
        f"{model} --draws 4000 --measurement-seeds 1 --observables heap_aor"
    )
    assert options.design_options(design_config) == (
        f"{model} --measurement-seeds 1 --observables heap_aor --candidates 0.06 0.03 0.12 0.24"
        " --truths 200 --branches 2 --separated-mass 0.9"
    )
    design_config["design"]["uncertainty"] = 0.5
    assert options.design_options(design_config).endswith("--separated-mass 0.9 --uncertainty 0.5")


def test_surrogate_options_are_those_of_the_settings(heap_drum_config) -> None:
    sur = heap_drum_config["surrogate"]
    nn = options.surrogate_options(heap_drum_config, NNSettings.schema_keys())
    assert nn == (
        "--search-size 12 --ensemble-size 5 --epochs 400 --batch-size 32 --learning-rate 0.01"
        " --trend none --inputs log --uncertainty residual_gp --seed-noise 0.8"
        " --validation-fraction 0.15 --test-fraction 0.15"
    )
    heap = options.surrogate_options(heap_drum_config, RFSettings.schema_keys())
    drum = options.surrogate_options(heap_drum_config, RFSettings.schema_keys(), drum=True)
    assert drum == "--observable drum_aor " + heap and "--no-search" in drum
    # a drum NN learns with the drum's seed noise, the heap NN with the heap's
    drum_nn = options.surrogate_options(heap_drum_config, NNSettings.schema_keys(), drum=True)
    drum_noise = heap_drum_config["grainlearning"]["drum_noise"]
    assert drum_nn == "--observable drum_aor " + nn.replace(
        f"--seed-noise {sur['seed_noise']}", f"--seed-noise {drum_noise}"
    )
    assert drum_noise != sur["seed_noise"]
    for kind in ("nn", "rf"):
        keys = CandidateSettings.schema_keys(kind=kind)
        rendered = options.surrogate_options(heap_drum_config, keys)
        assert rendered.split()[::2] == [options.option_name(field) for field in keys]


def test_drum_candidate_and_validation_options(heap_drum_config, default_config) -> None:
    model = ["results/m/surrogate/models/drum_aor/rf_round0.joblib"]
    assert options.drum_candidate_options(heap_drum_config, model, 38.5) == (
        f"--drum-model {model[0]} --drum-target 38.5 --drum-seed-noise 0.49"
    )
    assert options.drum_candidate_options(default_config, [], None) == ""
    assert options.validation_options("validation", None) == ""
    assert options.validation_options("rf_round1", None) == "--round 1"
    assert options.validation_options("nn_round0", 38.5) == "--round 0 --drum-target 38.5"
    # the leading space the jobs of existing stores have (their params, rerun triggers)
    assert options.validation_options("validation", 38.5) == " --drum-target 38.5"


def test_report_options_leave_out_empty_and_unknown_inputs() -> None:
    class Inputs:
        gl = ["a/summary.json"]
        states = []
        references = ["r/round_0.json", "r/round_1.json"]

    assert options.report_options(Inputs(), ("gl", "states", "references", "design")) == (
        "--gl-summaries a/summary.json --references r/round_0.json r/round_1.json"
    )


def test_the_direct_check_runs_at_its_own_scale_and_wall_time_limit(default_config) -> None:
    config = {
        **default_config,
        "check_scale": {**default_config["check_scale"], "size_factor": 30, "max_wall_time": 9e3},
    }
    large = options.heap_options(config, "large", ("size_factor", "max_wall_time"))
    reference = options.heap_options(config, "reference", ("size_factor", "max_wall_time"))
    assert large == "--size-factor 30 --max-wall-time 9000.0 --engine-target portable"
    limit = default_config["heap"]["max_wall_time"]
    assert reference == f"--size-factor 15 --max-wall-time {limit} --engine-target portable"
    assert options.check_scale_options(config) == "--combinations 2 --replicates 2"
