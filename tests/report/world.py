"""A small but complete set of report inputs, written in the real formats by the real stage code.

A toy heap stands in for the DEM: AoR_ref = 20 + 10 mu_s + 15 mu_r + 2 Bo - e at the reference
scale f = 15 (33 deg is a ridge in mu_s / mu_r), and the calibration scale f = 8 reads 4.4 deg
higher. Seed noise is a fixed function of (parameters, seed), so every file is reproducible.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from demcal.calibrate.grainlearning import FilterSettings, run_iteration
from demcal.calibrate.sampling import draw_samples
from demcal.calibrate.state import build_state
from demcal.calibrate.summary import summarize
from demcal.errors import DemcalError
from demcal.materials import load_material
from demcal.parameters import PARAMETERS
from demcal.tables import TABLE_COLUMNS, observable_matrix, write_table
from demcal.validation import select_distinct, validation_samples, validation_table

REPO = Path(__file__).resolve().parents[2]
MATERIAL_FILE = REPO / "config" / "materials" / "limestone.yaml"
MATERIAL = load_material(MATERIAL_FILE)
MEASURED, CORRECTION = 33.0, 4.4
T_CAL = MEASURED + CORRECTION
F_CAL, F_REF = 8, 15
TOL = 1.0


def run_report(argv: list[str]) -> int:
    """`demcal <report command>` as the entry point runs it (report module only)."""
    from demcal.cli import build_parser

    args = build_parser(("report",)).parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except DemcalError as exc:
        print(f"demcal {args.command}: error: {exc}", file=sys.stderr)
        return 2


def toy_aor(theta: np.ndarray, seeds, scale: int = F_CAL) -> np.ndarray:
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    clean = 20 + 10 * theta[:, 1] + 15 * theta[:, 2] + 2 * theta[:, 3] - theta[:, 0]
    noise = np.array(
        [
            np.random.default_rng([int(s), int(1e6 * t.sum())]).normal(0, 0.3)
            for t, s in zip(theta, seeds, strict=True)
        ]
    )
    return clean + noise + (CORRECTION if scale == F_CAL else 0.0)


def table(theta, seeds, aor, failed=()) -> pd.DataFrame:
    """An AoR table in the architecture.md columns; `failed` runs time out (empty AoR)."""
    n = len(theta)
    frame = pd.DataFrame(np.asarray(theta, dtype=float), columns=list(PARAMETERS))
    frame.insert(0, "run", np.arange(n))
    frame["seed"] = np.asarray(seeds, dtype=int)
    bad = np.isin(np.arange(n), failed) | ~np.isfinite(np.asarray(aor, dtype=float))
    frame["status"] = np.where(bad, "timeout", "ok")
    frame["reason"] = np.where(bad, "max_sim_time reached", "")
    aor = np.where(bad, np.nan, aor)
    frame["aor"], frame["aor_first"], frame["aor_profile"] = aor, aor, aor - 0.5
    frame["particles_inserted"], frame["particles_kept"] = 2000, 1800
    frame["sim_time"], frame["wall_time"] = 0.3, 10.0
    return frame.loc[:, list(TABLE_COLUMNS)]


def write_json(path: Path, data: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, allow_nan=False))
    return path


def heap_table(k: int, theta: np.ndarray, seeds: np.ndarray) -> pd.DataFrame:
    """Iteration k's toy heap table: run 5 of iteration 0 times out."""
    return table(theta, seeds, toy_aor(theta, seeds), failed=(5,) if k == 0 else ())


def gl_study(
    root: Path,
    iterations: int = 3,
    n: int = 12,
    make_table=heap_table,
    observables=None,
    material=MATERIAL,
) -> dict:
    """A GrainLearning study on the toy: tables (`make_table(k, theta, seeds)`), states,
    summary.json; `observables` (a `demcal.calibrate.stages.ObservableTargets`) for a study on
    several observables, else the heap AoR alone; under `material`'s priors (limestone has
    none), as `demcal sample` and `gl-update` honour them."""
    ranges = material.attempts["default"]
    prior = material.attempt_prior("default") if material.priors else None
    names = ("heap_aor",) if observables is None else observables.names
    targets = np.array([T_CAL]) if observables is None else observables.targets
    weights = None if observables is None else observables.observation_weights
    recorded = {} if observables is None else {"observables": observables.as_dict()}
    d = root / "gl_default"
    theta = draw_samples(ranges, "halton", n)
    if prior is not None:
        theta = prior.from_unit(ranges.to_unit(theta))
    states, tables, paths = [], [], {"states": [], "tables": []}
    previous = None
    for k in range(iterations):
        seeds = 100 * k + np.arange(n)
        t = make_table(k, theta, seeds)
        path = d / "tables" / f"iter_{k}.csv"
        write_table(path, t)
        result = run_iteration(
            theta,
            observable_matrix(t, names),
            targets,
            ranges,
            FilterSettings(),
            n,
            seed=k,
            sigma_previous=None if previous is None else previous.sigma.sigma,
            proposal=None if previous is None else previous.mixture,
            observation_weights=weights,
            prior=prior,
        )
        state = build_state(
            material="limestone",
            attempt="default",
            iteration=k,
            table_path=path,
            table=t,
            target=T_CAL,
            ranges=ranges,
            settings=FilterSettings(),
            result=result,
            seed=k,
            packing_seed=100 * k,
            next_samples_path=d / "samples" / f"iter_{k + 1}.csv",
            priors=material.priors_as_given(),
            **recorded,
        )
        paths["states"].append(write_json(d / "state" / f"iter_{k}.json", state))
        paths["tables"].append(path)
        states.append(state)
        tables.append(t)
        previous, theta = result, result.next_samples
    summary = summarize(states, tables, T_CAL, TOL, material="limestone", attempt="default")
    paths["summary"] = write_json(d / "summary.json", summary)
    runs = pd.concat(tables, ignore_index=True)
    return {**paths, "summary_data": summary, "runs": runs, "tables_data": tables}


def validate(path: Path, cands: pd.DataFrame, method: str, extra: dict, seed0: int, failed=()):
    """Replicate validation (2 seeds) of `cands` on the toy at f = 8: table CSV + JSON."""
    samples = validation_samples(cands, 2, seed0)
    theta = samples[list(PARAMETERS)].to_numpy()
    t = table(theta, samples["seed"], toy_aor(theta, samples["seed"]), failed=failed)
    table_path = path.parent.parent / "tables" / f"{path.stem}.csv"
    write_table(table_path, t)
    _, summary = validation_table(cands, t, T_CAL, TOL, method)
    return write_json(path, summary | {"scale": F_CAL, "table": str(table_path), **extra}), summary


def ridge_candidates(mu_s, offsets, source: str) -> pd.DataFrame:
    """Candidates on (or `offsets` deg off) the f = 8 ridge: mu_r solved from mu_s."""
    e, bo = 0.8, 0.3
    mu_s = np.asarray(mu_s, dtype=float)
    mu_r = (T_CAL - CORRECTION - 20 - 10 * mu_s - 2 * bo + e + np.asarray(offsets)) / 15
    frame = pd.DataFrame(
        {
            "candidate": np.arange(len(mu_s)),
            "restitution": e,
            "sliding_friction": mu_s,
            "rolling_friction": mu_r,
            "bond_number": bo,
        }
    )
    frame["predicted_aor"] = T_CAL
    frame["source"] = source
    return frame


def build_world(
    root: Path, with_reference: bool = True, reference_aor=None, material=MATERIAL
) -> dict:
    """Every input of `compare` and `calibrated`, laid out as the workflow does; `material`
    (default limestone, no priors) with priors runs the study and the training design under
    them (the toy's surrogate candidates hold e = 0.8 and Bo = 0.3)."""
    m = root / "results" / "limestone"
    gl = gl_study(m, material=material)
    runs = gl["runs"]
    ok = runs["status"] == "ok"
    unit = MATERIAL.attempts["default"].to_unit(runs[list(PARAMETERS)].to_numpy())
    error = np.where(ok, np.abs(runs["aor"] - T_CAL), np.inf)
    pick = select_distinct(unit, error, 3, TOL).rows
    gl_cands = runs.iloc[pick][list(PARAMETERS)].reset_index(drop=True)
    gl_cands.insert(0, "candidate", np.arange(len(gl_cands)))
    gl_val, gl_val_data = validate(
        m / "gl_default" / "validation" / "validation.json",
        gl_cands,
        "grainlearning",
        {"study": "gl_default"},
        2000,
    )
    sur = m / "surrogate"
    rng = np.random.default_rng(7)
    lhs = (
        material.prior()
        .fixed_only()
        .hold_fixed(material.surrogate_ranges.from_unit(rng.random((40, 4))))
    )
    train = sur / "tables" / "train.csv"
    write_table(train, table(lhs, 1 + np.arange(40), toy_aor(lhs, 1 + np.arange(40)), (3, 17)))
    vals, val_data = {}, {}
    specs = {
        "nn_round0": ([0.1, 0.3, 0.5, 0.7], [0.0, 0.2, 2.5, -0.1], (), 3000),
        "rf_round0": ([0.2, 0.4, 0.6], [0.1, -3.0, 0.0], (1,), 3100),
        "nn_round1": ([0.15, 0.35, 0.55], [-0.2, 0.1, 0.3], (), 3200),
    }
    for name, (mu_s, off, failed, seed0) in specs.items():
        method, r = name.split("_round")
        vals[name], val_data[name] = validate(
            sur / "validation" / f"{name}.json",
            ridge_candidates(mu_s, off, name),
            method,
            {"study": "surrogate", "round": int(r)},
            seed0,
            failed,
        )
    gl_tables = [str(p) for p in gl["tables"]]
    metrics = {}
    for name, extra in (
        ("nn_round0", []),
        ("rf_round0", []),
        ("nn_round1", ["nn_round0", "rf_round0"]),
    ):
        method = name.split("_")[0]
        tables = [str(train), *gl_tables, *(str(sur / "tables" / f"{e}.csv") for e in extra)]
        metrics[name] = write_json(
            sur / "models" / f"{name}.json",
            {
                "method": method,
                "mae": 0.6,
                "rmse": 0.8,
                "training_rows": 70,
                "heldout_rows": 18,
                "excluded": {"count": 3},
                "parity": {"true": [33.0, 35.0, 37.0], "predicted": [33.4, 34.6, 37.5]},
                "tables": tables,
                "training_time": 30.0,
            },
        )
    world = {
        "root": root,
        "gl": gl,
        "gl_validation": gl_val,
        "gl_validation_data": gl_val_data,
        "validations": vals,
        "validation_data": val_data,
        "metrics": metrics,
        "train": train,
        "references": [],
        "material": material,
    }
    if with_reference:
        world["references"].append(reference_round(m, val_data, gl_val_data, reference_aor))
        world["reference_tables"] = [m / "reference" / "tables" / "round_0.csv"]
    return world


def run_tables(world: dict, key: str) -> pd.DataFrame:
    """Every run of one scale: `calibration` (GL iterations, training set, validations at f = 8)
    or `reference` (the reference rounds' reruns at f = 15)."""
    if key == "reference":
        paths = world.get("reference_tables", [])
    else:
        vals = [world["gl_validation"], *world.get("validations", {}).values()]
        vals += [world["nn_validation"]] if "nn_validation" in world else []  # the drum world
        paths = [*world["gl"]["tables"], *([world["train"]] if "train" in world else [])]
        paths += [json.loads(Path(v).read_text())["table"] for v in vals]
    frames = [pd.read_csv(p) for p in paths]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def posterior_files(world: dict, out: Path, measurements=None, **options) -> dict:
    """`reference_posterior` on the world's run store, written as the workflow writes it:
    posterior.json (the document, json) and draws.csv (header row, no index). Small settings
    (2^14 points, 256 Sobol base points); b ~ N(2, 1), the toy's 4.4 deg between f = 8 and 15
    being b ~ 2; the prior is the world's material's."""
    from demcal.posterior.stage import reference_posterior

    material = world.get("material", MATERIAL)
    settings = {"n_points": 2**14, "sobol_base": 256, "b_mean": 2.0, "b_std": 1.0} | options
    settings.setdefault("priors", material.priors)
    doc, draws, _ = reference_posterior(
        run_tables(world, "calibration"),
        run_tables(world, "reference"),
        MATERIAL.surrogate_ranges.lower_array,
        MATERIAL.surrogate_ranges.upper_array,
        F_CAL,
        F_REF,
        measurements or [("heap_aor", MEASURED, 0.5)],
        **settings,
    )
    out.mkdir(parents=True, exist_ok=True)
    (out / "posterior.json").write_text(json.dumps(doc, indent=1))
    pd.DataFrame(draws, columns=list(PARAMETERS)).to_csv(out / "draws.csv", index=False)
    return {"posterior": out / "posterior.json", "draws": out / "draws.csv", "doc": doc,
            "draws_data": draws}  # fmt: skip


DEFAULT_REFERENCE_AOR = [
    [33.0, 33.02, None],  # closest mean, but one seed timed out: never recommended
    [33.2, 33.3, 33.1],  # valid, error 0.2: the recommendation
    [32.6, 33.9, 33.5],  # valid, error 0.33
    [35.0, 35.2, 34.8],  # too high at f = 15
]


def reference_round(m: Path, val_data: dict, gl_val: dict, reference_aor=None) -> Path:
    """Round 0 at f = 15: the first four calibration-valid combinations, 3 seeds each."""
    aor = DEFAULT_REFERENCE_AOR if reference_aor is None else reference_aor
    valid = [
        (name, row)
        for name, data in (("gl_default", gl_val), *val_data.items())
        for row in data["rows"]
        if row["valid"]
    ][: len(aor)]
    assert len(valid) == len(aor), "the toy world must give enough calibration-valid rows"
    cands = pd.DataFrame([{p: row[p] for p in PARAMETERS} for _, row in valid])
    cands.insert(0, "candidate", np.arange(len(cands)))
    samples = validation_samples(cands, 3, 5000)
    values = np.array([np.nan if a is None else a for seeds in aor for a in seeds], dtype=float)
    t = table(samples[list(PARAMETERS)].to_numpy(), samples["seed"], values)
    write_table(m / "reference" / "tables" / "round_0.csv", t)
    frame, summary = validation_table(cands, t, MEASURED, TOL, "reference")
    combos = []
    for (source, row), (_, ref) in zip(valid, frame.iterrows(), strict=True):
        combos.append(
            {
                "candidate": int(ref["candidate"]),
                **{p: row[p] for p in PARAMETERS},
                "source": source,
                "calibration_aor_mean": row["dem_aor_mean"],
                "calibration_aor_std": row["dem_aor_std"],
                "calibration_replicates": row["n_ok"],
                "reference_aor_mean": ref["dem_aor_mean"],
                "reference_aor_std": ref["dem_aor_std"],
                "reference_replicates": 3,
                "reference_statuses": ref["statuses"],
                "valid": bool(ref["valid"]),
            }
        )
    data = {
        "format": "demcal-reference/1",
        "material": "limestone",
        "round": 0,
        "calibration_scale": F_CAL,
        "reference_scale": F_REF,
        "measured_aor": MEASURED,
        "calibration_target": T_CAL,
        "correction": {"method": "scale-law prior", "value_deg": CORRECTION, "details": {}},
        "tolerance": TOL,
        "replicates": 3,
        "validation": summary | {"scale": F_REF, "study": "reference", "round": 0},
        "combinations": combos,
        "dem_runs": {"calibration_scale": 212, "reference_scale": len(t)},
        "wall_time_dem": {"calibration_scale": 2120.0, "reference_scale": 10.0 * len(t)},
        "converged": True,
        "next_calibration_target": None,
    }
    return write_json(m / "reference" / "round_0.json", json.loads(json.dumps(data, default=_py)))


def _py(value):
    return value.item() if hasattr(value, "item") else value
