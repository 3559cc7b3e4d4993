# The posterior of the parameters at the reference scale, from every run of the material: an
# emulator of the cheap-scale AoR, the scale-transfer offset learned from the reference reruns,
# and the error model of docs/posterior.md. It decides calibrated.yaml's intervals and verdicts.


rule posterior:
    input:
        tables=lambda w: calibration_tables(w.material),
        references=lambda w: ref_tables(w.material),
    output:
        document="results/{material}/posterior/posterior.json",
        draws="results/{material}/posterior/draws.csv",
    log:
        "results/{material}/logs/posterior.log",
    conda:
        "../envs/demcal.yaml"
    params:
        material=material_file,
        depends=material_part("measurements", "surrogate_ranges"),
        references=lambda w, input: (
            f"--reference-tables {' '.join(input.references)}"
            if input.references
            else ""
        ),
        seed=lambda w: stable_seed("posterior", w.material),
        options=(
            f"--calibration-scale {HEAP['size_factor']}"
            f" --reference-scale {HEAP['reference_scale']}"
            f" --scale-slope {REF['scale_slope']}"
            f" --scale-slope-std {POSTERIOR['scale_slope_std']}"
            f" --points {POSTERIOR['points']} --draws {POSTERIOR['draws']}"
            f" --measurement-seeds {POSTERIOR['measurement_seeds']}"
            f" --observables {' '.join(OBS)}"
        ),
    shell:
        "demcal posterior --material {params.material} --tables {input.tables}"
        " {params.references} {params.options} --seed {params.seed}"
        " --out {output.document} --out-draws {output.draws} > {log} 2>&1"
