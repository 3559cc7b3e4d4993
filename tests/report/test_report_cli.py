"""The figure commands moved to the report module keep their options and outputs."""

from __future__ import annotations

from tests.report.world import MATERIAL_FILE, run_report

PNG = b"\x89PNG\r\n\x1a\n"


def test_gl_plot(world, tmp_path):
    gl = world["gl"]
    args = ["gl-plot", "--material", str(MATERIAL_FILE), "--attempt", "default"]
    args += ["--states", *map(str, gl["states"]), "--tables", *map(str, gl["tables"])]
    assert run_report([*args, "--out-dir", str(tmp_path)]) == 0
    for name in ("parameters_vs_aor.png", "sigma_ess.png", "posterior.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG


def test_gl_plot_rejects_states_out_of_order(world, tmp_path, capsys):
    gl = world["gl"]
    args = ["gl-plot", "--material", str(MATERIAL_FILE), "--attempt", "default"]
    args += ["--states", *map(str, gl["states"][::-1]), "--tables", *map(str, gl["tables"])]
    assert run_report([*args, "--out-dir", str(tmp_path / "out")]) == 2
    assert "iteration/attempt" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_surrogate_plot(world, tmp_path):
    args = ["surrogate-plot", "--metrics", str(world["metrics"]["nn_round0"])]
    args += ["--validations", *map(str, world["validations"].values())]
    assert run_report([*args, "--out-dir", str(tmp_path)]) == 0
    for name in ("parity_nn.png", "candidates.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG
