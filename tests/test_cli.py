"""Tests of the ``impactpb`` command line: exit codes, one-line errors, outputs."""

from __future__ import annotations

import contextlib
import copy
import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from call_counter import count_calls
from config_data import DATA, PASSIVE, VALID, raw_valid
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from impactpb.cli import main
from impactpb.shipped import config_path, shipped_configs


def run_cli(args: list[str]) -> tuple[int, str, str]:
    """Run ``main`` in-process; return (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(args)
    return code, out.getvalue(), err.getvalue()


def assert_one_line_error(stderr: str, pattern: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    import re

    assert re.search(pattern, lines[0]), f"{pattern!r} not in {lines[0]!r}"
    return lines[0]


def _set(raw: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(raw)
    node = out
    keys = dotted.split(".")
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return out


UNION_WITH_BUMP = {
    "type": "union",
    "parts": [
        {"type": "plane", "point": [-0.2, 0, 0], "normal": [1, 0, 0]},
        # a small ball on the reference's mid-cycle tip path (tip at s = 0.5 s is near
        # (-0.089, -0.307) m): the reference tip enters it during the free flight
        {"type": "sphere", "center": [-0.09, -0.305, 0], "radius": 0.02},
    ],
}

# Bad inputs: (case, mutations, expected pattern of the error line).
BAD_INPUTS: list[tuple[str, dict[str, Any], str]] = [
    ("unknown key", {"controller.kpp": [25, 4]},
     r"^error: controller\.kpp: unknown key \(did you mean 'kp'\? allowed: type, gains, kv, "
     r"kp, torque_limit, alpha, beta, update, filter, filter_cutoff, leakage\) "
     r"\(exp\.yaml, line \d+\)$"),
    ("wrong type", {"sim.duration": "twenty"},
     r"^error: sim\.duration: expected a number, got 'twenty' \(exp\.yaml, line \d+\)$"),
    ("wrong number of gains", {"controller.kv": [5, 2, 1]},
     r"^error: controller\.kv: expected 2 values for a 2-joint robot, got 3 "
     r"\(exp\.yaml, line \d+\)$"),
    ("negative gain", {"controller.kp": [25, -4]},
     r"^error: controller\.kp: expected non-negative gains, got -4 for joint 1"),
    ("restitution 1.5", {"impact.restitution": 1.5},
     r"^error: impact\.restitution: expected a value <= 1\.0, got 1\.5"),
    ("unknown robot name", {"robot": {"example_robot_data": "ur55"}},
     r"^error: robot\.example_robot_data: unknown arm 'ur55' \(known names: .*\bur5\b"),
    ("unknown tip frame", {"robot.tip_frame": "tool9"},
     r"^error: robot\.tip_frame: unknown tip frame 'tool9'; frames that move with the arm: "
     r".*\btip\b"),
    ("URDF with negative mass", {"robot.urdf": str(DATA / "negative_mass_2link.urdf")},
     r"^error: \S*negative_mass_2link\.urdf: link 'link2' has a negative mass -2\.0 kg"),
    ("surface unreachable by the arm",
     {"surface.point": [-2.0, 0, 0], "reference.impact_point": [-2.0, 0, 0]},
     r"^error: reference\.impact_point: impact point \[-2\.0, 0\.0, 0\.0\] m cannot be "
     r"reached from q_seed .*out of reach"),
    ("impact point not on the surface", {"reference.impact_point": [-0.1, -0.3, 0]},
     r"^error: reference\.impact_point: impact point \[-0\.1, -0\.3, 0\.0\] m is not on the "
     r"surface: signed distance f = 0\.1 m"),
    ("reference leaves the free side", {"surface": UNION_WITH_BUMP},
     r"^error: reference: the reference tip reaches the surface during the free flight: "
     r"f = -0\.\d+ m at s = 0\.\d+ s"),
    ("initial state inside the surface", {"initial.dq": [-1.0, 0.0]},
     r"^error: initial\.dq: the initial tip is inside the surface: f = -0\.\d+ m < 0"),
    ("duration <= 0", {"sim.duration": 0},
     r"^error: sim\.duration: expected a value > 0\.0, got 0"),
    ("negative duration", {"sim.duration": -5.0},
     r"^error: sim\.duration: expected a value > 0\.0, got -5\.0"),
    ("control_rate <= 0", {"sim.control_rate": 0},
     r"^error: sim\.control_rate: expected a value > 0\.0, got 0"),
    ("negative control_rate", {"sim.control_rate": -1000},
     r"^error: sim\.control_rate: expected a value > 0\.0, got -1000"),
]


@pytest.mark.parametrize(("case", "mutations", "pattern"), BAD_INPUTS,
                         ids=[c[0] for c in BAD_INPUTS])
def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, case: str, mutations: dict[str, Any], pattern: str
) -> None:
    raw = raw_valid()
    for key, value in mutations.items():
        raw = _set(raw, key, value)
    path = tmp_path / "exp.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    code, out, err = run_cli(["check", str(path)])
    assert code == 2, (case, out, err)
    assert_one_line_error(err, pattern)


def test_missing_file_and_yaml_syntax_error(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    code, _, err = run_cli(["check", str(missing)])
    assert code == 2
    assert_one_line_error(err, rf"^error: {missing}: no such config file$")
    code, _, err = run_cli(["run", str(missing), "--quiet"])
    assert code == 2
    assert_one_line_error(err, r"no such config file")
    code, _, err = run_cli(["check", str(DATA / "bad_yaml_syntax.yaml")])
    assert code == 2
    assert_one_line_error(err, r"^error: \S*bad_yaml_syntax\.yaml, line 7, column 7: "
                               r"invalid YAML: expected ',' or ']', but got ':'")


def test_bad_overrides_and_arguments() -> None:
    code, _, err = run_cli(["check", str(VALID), "--set", "sim.duration"])
    assert code == 2
    assert_one_line_error(err, r"^error: --set sim\.duration: expected key=value")
    code, _, err = run_cli(["run", str(VALID), "--set", "sim.duration=-1", "--quiet"])
    assert code == 2
    assert_one_line_error(err, r"^error: sim\.duration: expected a value > 0\.0, got -1 "
                               r"\(from --set\)$")
    code, _, err = run_cli(["run"])
    assert code == 2
    assert_one_line_error(err, r"^error: impactpb run: the following arguments are required: "
                               r"CONFIG")
    code, _, err = run_cli(["frobnicate"])
    assert code == 2
    assert_one_line_error(err, r"invalid choice: 'frobnicate'")
    code, _, err = run_cli([])
    assert code == 2 and "a command is required" in err
    code, out, _ = run_cli(["--version"])
    assert code == 0


def test_debug_shows_the_traceback() -> None:
    code, _, err = run_cli(["check", str(VALID), "--set", "sim.duration=0", "--debug"])
    assert code == 2
    assert "Traceback" in err and "ConfigError" in err
    assert err.strip().splitlines()[-1].startswith("error: sim.duration")


def test_check_prints_the_reference_conditions() -> None:
    code, out, err = run_cli(["check", str(VALID)])
    assert code == 0, err
    assert err == ""
    assert "robot: uemura_2link, n = 2, tip frame 'tip'" in out
    assert "c_wmax = " in out and "c_v = " in out
    assert "normal speed 0.6 m/s into the surface, 0.3 m/s out after it" in out
    assert "feasible (free side)" in out
    assert out.strip().endswith("ok: the config is valid")


def test_check_prints_the_papers_conditions_and_35_violated() -> None:
    """The paper's own gains violate (35) on joint 2: α Kp₂ − β α² = 5·4 − 1·25 = −5 < 0."""
    code, out, err = run_cli(["check", "paper_2link"])
    assert code == 0, err
    lines = out.splitlines()
    j1 = next(line for line in lines if line.strip().startswith("(35) joint1:"))
    j2 = next(line for line in lines if line.strip().startswith("(35) joint2:"))
    # joint 1: Kv − β = 5 − 1 = 4 (margin 5/1), α Kp − β α² = 125 − 25 = 100 (margin 25/5)
    assert "Kv + d - beta = 4 (margin 5)" in j1 and "= 100 (margin 5)" in j1
    assert j1.endswith(": holds")
    # joint 2: Kv − β = 2 − 1 = 1 (margin 2), α Kp − β α² = −5 (margin Kp/(αβ) = 0.8)
    assert "Kv + d - beta = 1 (margin 2)" in j2 and "= -5 (margin 0.8)" in j2
    assert j2.endswith(": VIOLATED")
    v21 = next(line for line in lines if line.strip().startswith("(21)"))
    assert v21.endswith(": holds") and "alpha = 5 1/s" in v21
    assert "(13) c_wmax = 1.973: holds; (14) c_v = 5.091 1/s: holds" in out
    controller = next(line for line in lines if line.startswith("controller:"))
    assert ", update causal, filter none" in controller and "leakage" not in controller
    assert out.strip().endswith("ok: the config is valid")


@pytest.mark.parametrize(("name", "overrides"), [
    ("paper_2link_pd", []), ("paper_2link", ["controller.beta=0"])])
def test_check_prints_every_margin_of_a_pd_and_of_beta_zero(name: str,
                                                             overrides: list[str]) -> None:
    """A PD's V (21) margins are α_max/α for V's own α; β = 0 leaves (35) unbounded."""
    args = ["check", name] + [x for o in overrides for x in ("--set", o)]
    code, out, err = run_cli(args)
    assert code == 0, err
    assert out.strip().endswith("ok: the config is valid")
    v21 = next(line for line in out.splitlines() if line.strip().startswith("(21)"))
    assert "inf" not in v21 and v21.endswith(": holds")
    if overrides:
        assert "Kv + d - beta = 5 (margin inf)" in out


def test_check_describes_the_learning_update_before_and_after_its_options() -> None:
    from impactpb.cli.check import _describe_controller

    base = {"type": "repetitive", "kv": [5.0, 2.0], "kp": [25.0, 4.0], "alpha": 5.0,
            "beta": 1.0}
    assert _describe_controller(base).endswith("update causal, filter none")
    text = _describe_controller({**base, "update": "literal", "filter": "gaussian",
                                 "filter_cutoff": 20.0, "leakage": 0.01})
    assert text.endswith("update literal, filter gaussian (20 Hz), leakage 0.01")
    assert "update" not in _describe_controller({"type": "pd", "kv": [5.0], "kp": [25.0]})


def test_check_passive_config() -> None:
    code, out, err = run_cli(["check", str(PASSIVE)])
    assert code == 0, err
    assert "reference: none (passive run)" in out
    assert "controller: none (tau = 0)" in out
    assert "ticks: in Python (no reference)" in out


@pytest.mark.parametrize(("name", "ticks"), [
    ("paper_2link", "ticks: compiled"),
    ("studies/h_noise", "ticks: in Python (the plant's measurement delay, noise or Coulomb"),
    ("studies/d_random_e", "ticks: compiled"),
])
def test_check_says_which_tick_loop_runs(name: str, ticks: str) -> None:
    code, out, err = run_cli(["check", name])
    assert code == 0, err
    assert ticks in out


def test_robots_lists_the_arms() -> None:
    code, out, err = run_cli(["robots"])
    assert code == 0, err
    rows = {line.split()[0]: line.split() for line in out.splitlines()[1:] if line.strip()
            and not line.startswith(" ") and ":" not in line}
    assert rows["ur5"][1:3] == ["6", "tool0"]
    assert rows["panda"][1:3] == ["7", "panda_hand_tcp"]
    assert rows["double_pendulum"][1] == "2"
    assert "  ur5: " in out and "tool0" in out


def test_configs_lists_the_shipped_configs(tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(["configs"])
    assert code == 0, err
    rows = {line.split()[0]: line.split() for line in out.splitlines()[1:] if line.strip()
            and not line.startswith(("in ", "run "))}
    assert set(rows) == set(shipped_configs(groups=True))
    assert rows["paper_2link"][1:] == ["uemura_2link", "plane", "repetitive"]
    assert rows["paper_2link_pd"][-1] == "pd"
    assert rows["ur5_hammer_table"][1] == "ur5"
    assert f"in {config_path('paper_2link').parent}" in out


def test_run_a_zoo_config_by_name_from_anywhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # no configs/ folder here
    code, out, err = run_cli(["run", "zoo/ur5", "--quiet", "--no-figures", "--out", "r",
                              "--set", "sim.duration=0.3"])
    assert code == 0, err
    assert (tmp_path / "r" / "metrics.json").is_file()
    code, out, err = run_cli(["check", "zoo/nope"])
    assert code == 2 and "nor a shipped config of that name" in err and "zoo/ur5" in err


def test_check_and_run_a_shipped_config_by_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # no configs/ folder here
    code, out, err = run_cli(["check", "paper_2link"])
    assert code == 0, err
    assert out.startswith(f"config: paper_2link (name paper_2link, shipped: "
                          f"{config_path('paper_2link')})")
    assert out.strip().endswith("ok: the config is valid")
    code, out, err = run_cli(["run", "passive_2link.yaml", "--quiet", "--no-figures",
                              "--set", "sim.duration=0.05"])
    assert code == 0, err
    assert (tmp_path / "runs" / "passive_2link" / "metrics.json").is_file()


def test_unknown_config_name_lists_the_shipped_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(["check", "paper_2lnk"])
    assert code == 2
    assert_one_line_error(err, r"^error: paper_2lnk: no such config file, nor a shipped config "
                               r"of that name \(shipped configs: .*\bpaper_2link\b.*\)$")


def _check_config(tmp_path: Path, raw: dict[str, Any]) -> tuple[Path, list[str]]:
    """Write ``raw`` as ``tmp_path/arm.yaml``, run ``impactpb check`` on it (it must pass);
    the config's path and the lines printed."""
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    code, out, err = run_cli(["check", str(path)])
    assert code == 0, err
    return path, out.splitlines()


def test_check_lists_what_the_urdf_carries_but_is_ignored(tmp_path: Path) -> None:
    text = (DATA.parent / "three_link_arm.urdf").read_text()
    text = text.replace('<dynamics damping="0.1"/>', '<dynamics damping="0.1" friction="1.0"/>')
    (tmp_path / "arm.urdf").write_text(text)
    raw = yaml.safe_load((DATA / "user_three_link_table.yaml").read_text())
    raw["robot"]["urdf"] = "arm.urdf"
    raw["robot"]["armature"] = [0.01, 0.02, 0.0]
    _, lines = _check_config(tmp_path, raw)
    assert "joints: damping D = [0, 0.1, 0.05] N·m·s/rad, armature [0.01, 0.02, 0] kg·m^2" \
        in lines
    assert [line for line in lines if line.startswith("ignored:")] == [
        "ignored: joint2 friction 1.0 N·m (Coulomb friction is not modelled)"]
    code, out, err = run_cli(["check", str(VALID)])  # friction 0 in the paper's URDF
    assert code == 0, err
    assert "ignored:" not in out


def test_check_gives_a_prismatic_joint_its_own_units(tmp_path: Path) -> None:
    """A mixed arm: the prismatic lift's quantities print in m, m/s, N, N·s/m, kg."""
    (tmp_path / "arm.urdf").write_text((DATA.parent / "prismatic_lift_arm.urdf").read_text())
    raw = {
        "robot": {"urdf": "arm.urdf", "tip_frame": "tip", "gravity": [0.0, 0.0, -9.81]},
        "surface": {"type": "plane", "point": [0.0, 0.0, -0.1], "normal": [0.0, 0.0, 1.0]},
        "impact": {"restitution": 0.3},
        "reference": {"type": "cubic", "period": 0.8, "overrun": 0.2,
                      "impact_point": [0.18, 0.0, -0.1], "impact_velocity": [0.0, 0.0, -0.2],
                      "q_seed": [0.0, 0.3]},
        "controller": {"type": "pd", "kv": [100.0, 1.0], "kp": [1000.0, 10.0]},
        "initial": {"dq": [0.01, 0.02], "ddq": [0.0, 0.0]},
        "sim": {"duration": 1.0},
    }
    path, lines = _check_config(tmp_path, raw)
    assert "joints: damping D = [1, 0] N·m·s/rad (lift: N·s/m), armature [0, 0] kg·m^2 " \
        "(lift: kg)" in lines
    assert "limits (URDF, yourdfpy): velocity [2, 10] rad/s (lift: m/s), effort [100, 20] " \
        "N·m (lift: N)" in lines
    assert "ignored: lift friction 3.0 N (Coulomb friction is not modelled)" in lines
    assert any(line.startswith("controller: pd, kv = [100.0, 1.0] N·m·s/rad (lift: N·s/m), "
                               "kp = [1000.0, 10.0] N·m/rad (lift: N/m)") for line in lines)
    for prefix in ("initial: q(0) = ", "  q_r'(Td) = ", "  impact point "):
        line = next(line for line in lines if line.startswith(prefix))
        assert "(lift: m" in line, line
    code, out, err = run_cli(["run", str(path), "--out", str(tmp_path / "run"), "--no-figures"])
    assert code == 0, err
    summary = next(line for line in out.splitlines() if line.startswith("  impacts: "))
    assert summary.count(" rad (lift: m)") == 2, summary


def test_run_writes_the_outputs(tmp_path: Path) -> None:
    out_dir = tmp_path / "run"
    code, out, err = run_cli(["run", str(VALID), "--out", str(out_dir), "--no-figures",
                              "--set", "sim.duration=1.1"])
    assert code == 0, err
    for name in ("config.yaml", "trajectory.npz", "metrics.json"):
        assert (out_dir / name).is_file()
    assert not (out_dir / "figures").exists()
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["impacts"] >= 1
    assert metrics["simulated_time"] == pytest.approx(1.1)
    design = metrics["reference_design"]
    assert design["c_wmax"] > 0 and design["c_v"] > 0
    assert design["normal_impact_speed"] == pytest.approx(0.6)
    summary = out.strip().splitlines()
    assert summary[0].startswith("valid_2link: 1.1 s simulated")
    assert f"impacts: {metrics['impacts']}," in summary[1]
    assert f"outputs: {out_dir}/ (config.yaml, trajectory.npz, metrics.json)" in summary[2]
    # the written config runs again to the same trajectory
    again = tmp_path / "again"
    code, _, err = run_cli(["run", str(out_dir / "config.yaml"), "--out", str(again),
                            "--no-figures", "--quiet"])
    assert code == 0, err
    with np.load(out_dir / "trajectory.npz") as a, np.load(again / "trajectory.npz") as b:
        for key in ("t", "q", "v", "tau", "impact_t"):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_run_figures_show_the_cycle_table_of_the_metrics(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import impactpb.analysis as analysis

    calls = count_calls(monkeypatch, analysis, "cycle_table")
    out_dir = tmp_path / "r"
    code, out, err = run_cli(["run", str(VALID), "--out", str(out_dir), "--quiet",
                              "--set", "sim.duration=2.5"])
    assert code == 0, err
    cycles = json.loads((out_dir / "metrics.json").read_text())["cycles"]
    assert len(cycles) >= 2 and cycles[0]["v2_post"] is not None
    assert (out_dir / "figures" / "cycles.png").is_file()
    assert len(calls) == 1  # the figures draw the metrics' table, not a second evaluation


def test_run_says_why_its_ticks_ran_in_python(tmp_path: Path) -> None:
    code, out, err = run_cli(["run", str(PASSIVE), "--out", str(tmp_path / "p"),
                              "--no-figures", "--set", "sim.duration=0.5"])
    assert code == 0, err
    assert "ticks: in Python (no reference)" in out
    assert json.loads((tmp_path / "p" / "metrics.json").read_text())["tick_loop"] == \
        "no reference"
    code, out, err = run_cli(["run", str(VALID), "--out", str(tmp_path / "v"),
                              "--no-figures"])
    assert code == 0, err
    assert "ticks:" not in out
    assert json.loads((tmp_path / "v" / "metrics.json").read_text())["tick_loop"] == "compiled"


def test_run_batch_with_figures_and_html(tmp_path: Path) -> None:
    out_dir = tmp_path / "batch"
    code, out, err = run_cli([
        "run", str(VALID), "--out", str(out_dir), "--html", "--set", "sim.duration=1.1",
        "--set", "batch={size: 3, seed: 1, vary: {initial.dq: {uniform: [0, 0.1]}}}",
    ])
    assert code == 0, err
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["batch_size"] == 3 and len(metrics["robots"]) == 3
    assert metrics["worst"]["impacts_total"] == sum(r["impacts"] for r in metrics["robots"])
    with np.load(out_dir / "trajectory.npz") as npz:
        assert npz["q"].shape[0] == 3 and npz["q"].shape[2] == 2
    pngs = sorted(p.name for p in (out_dir / "figures").glob("*.png"))
    assert "joint_tracking.png" in pngs and "batch_summary.png" in pngs
    html = (out_dir / "scene.html").read_text()
    assert html.lstrip().lower().startswith("<!doctype html") or "<html" in html[:500].lower()
    assert "batch of 3: impacts per robot" in out
    assert f"figures/ ({len(pngs)} png)" in out and "scene.html (" in out


def test_default_out_dir_is_runs_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli(["run", str(PASSIVE), "--no-figures", "--quiet",
                              "--set", "sim.duration=0.05"])
    assert code == 0, err
    assert out == ""
    assert (tmp_path / "runs" / "passive_2link" / "metrics.json").is_file()


def test_simulation_failure_exits_1_and_saves_the_partial_run(tmp_path: Path) -> None:
    out_dir = tmp_path / "failed"
    # a joint-speed bound below the initial speed: the run diverges at once
    code, out, err = run_cli(["run", str(VALID), "--out", str(out_dir), "--no-figures",
                              "--quiet", "--set", "sim.max_speed=0.5"])
    assert code == 1, (out, err)
    line = assert_one_line_error(err, r"^error: simulation failed at t = ")
    assert f"partial trajectory and metrics saved in {out_dir}" in line
    metrics = json.loads((out_dir / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and metrics["failure"]["cause"]
    assert (out_dir / "trajectory.npz").is_file() and (out_dir / "config.yaml").is_file()


def test_view_of_a_missing_run_dir(tmp_path: Path) -> None:
    code, _, err = run_cli(["view", str(tmp_path / "nothing")])
    assert code == 2
    assert_one_line_error(err, r"no such run directory")
    code, _, err = run_cli(["view", str(tmp_path), "--speed", "0"])
    assert code == 2
    assert_one_line_error(err, r"--speed: expected a positive number")


class _TTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal(tmp_path: Path) -> None:
    err = _TTY()
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["run", str(VALID), "--out", str(tmp_path / "r"), "--no-figures",
                     "--set", "sim.duration=2.5"])
    assert code == 0, err.getvalue()
    bar = err.getvalue()
    assert "2.50/2.50 s sim" in bar  # simulated time
    assert "2 impacts" in bar  # impacts so far
    assert bar.endswith("\r")  # the bar is removed at the end (leave=False)
    # --quiet: no bar even on a terminal, and no summary
    err, out = _TTY(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["run", str(VALID), "--out", str(tmp_path / "q"), "--no-figures",
                     "--quiet", "--set", "sim.duration=0.2"])
    assert code == 0 and err.getvalue() == "" and out.getvalue() == ""


class FakeViewer:
    """Stands in for impactpb.viz.LiveViewer (no meshcat server in unit tests)."""

    instances: list[FakeViewer] = []

    def __init__(self, robot: Any, surface: Any = None, *, n_robots: int = 1) -> None:
        self.n_robots = n_robots
        self.displayed: list[np.ndarray] = []
        self.replays: list[dict[str, Any]] = []
        self.closed = False
        FakeViewer.instances.append(self)

    @property
    def url(self) -> str:
        return "http://127.0.0.1:7000/static/"

    def display(self, q: Any) -> None:
        self.displayed.append(np.array(q))

    def replay(self, t: Any, q: Any, speed: float = 1.0, q_d: Any = None,
               impacts: Any = None) -> int:
        self.replays.append({"t": np.asarray(t), "q": np.asarray(q), "speed": speed,
                             "q_d": q_d, "impacts": impacts})
        return 1

    def close(self) -> None:
        self.closed = True

    def __enter__(self) -> FakeViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@pytest.fixture
def fake_viewer(monkeypatch: pytest.MonkeyPatch) -> type[FakeViewer]:
    import impactpb.viz

    FakeViewer.instances = []
    monkeypatch.setattr(impactpb.viz, "LiveViewer", FakeViewer, raising=False)
    return FakeViewer


@pytest.mark.parametrize("config", [VALID, PASSIVE], ids=["repetitive", "passive"])
def test_run_viz_shows_the_measured_state_in_real_time(
    tmp_path: Path, fake_viewer: type[FakeViewer], config: Path
) -> None:
    code, out, err = run_cli(["run", str(config), "--viz", "--no-figures", "--quiet",
                              "--out", str(tmp_path / "v"), "--set", "sim.duration=0.3"])
    assert code == 0, err
    assert "meshcat viewer: http://127.0.0.1:7000/static/" in err
    (viewer,) = fake_viewer.instances
    assert viewer.closed
    assert len(viewer.displayed) >= 5  # ~30 frames per second of simulated time
    with np.load(tmp_path / "v" / "trajectory.npz") as npz:
        t, q = npz["t"], npz["q"]
    # every displayed configuration is a logged state of the run (the controller's input)
    for shown in viewer.displayed:
        assert shown.shape == (2,)
        assert np.min(np.max(np.abs(q - shown), axis=1)) < 1e-12
    # paced to real time: not faster than the simulated 0.3 s
    metrics = json.loads((tmp_path / "v" / "metrics.json").read_text())
    assert metrics["wall_time"] >= 0.25 and t[-1] == pytest.approx(0.3)


def test_view_replays_a_saved_run(tmp_path: Path, fake_viewer: type[FakeViewer]) -> None:
    run_dir = tmp_path / "run"
    code, _, err = run_cli(["run", str(VALID), "--out", str(run_dir), "--no-figures",
                            "--quiet", "--set", "sim.duration=1.1"])
    assert code == 0, err
    code, out, err = run_cli(["view", str(run_dir), "--speed", "2", "--delay", "0"])
    assert code == 0, err
    assert out.strip() == "meshcat viewer: http://127.0.0.1:7000/static/"
    (viewer,) = fake_viewer.instances
    (replay,) = viewer.replays
    assert replay["speed"] == 2.0
    with np.load(run_dir / "trajectory.npz") as npz:
        np.testing.assert_array_equal(replay["q"], npz["q"])
        np.testing.assert_array_equal(replay["t"], npz["t"])
        np.testing.assert_array_equal(replay["impacts"], npz["impact_q"])
    assert viewer.closed


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    return env


def test_python_m_impactpb_subprocess(tmp_path: Path) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "impactpb", "check", str(tmp_path / "missing.yaml")],
        capture_output=True, text=True, timeout=120, env=_env(), cwd=tmp_path,
    )
    assert res.returncode == 2
    assert res.stdout == ""
    assert res.stderr.strip() == f"error: {tmp_path / 'missing.yaml'}: no such config file"
    bad = tmp_path / "bad.yaml"
    raw = raw_valid()
    raw["controller"]["kv"] = [5, 2, 1]
    bad.write_text(yaml.safe_dump(raw, sort_keys=False))
    res = subprocess.run(
        [sys.executable, "-m", "impactpb", "check", str(bad)],
        capture_output=True, text=True, timeout=120, env=_env(), cwd=tmp_path,
    )
    assert res.returncode == 2
    assert res.stderr.strip().startswith(
        "error: controller.kv: expected 2 values for a 2-joint robot, got 3 (bad.yaml, line ")
    assert "Traceback" not in res.stderr


def test_console_script_help() -> None:
    script = Path(sys.executable).parent / "impactpb"
    if not script.exists():
        pytest.skip("console script not installed in this environment")
    res = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0
    for command in ("run", "check", "configs", "robots", "view"):
        assert command in res.stdout


def test_cli_start_is_light() -> None:
    code = ("import sys, impactpb.cli; "
            "print(sorted(m for m in ('pinocchio', 'matplotlib', 'meshcat') if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, env=_env())
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


# ===================================================================== property: mutations


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out: list[tuple[Any, ...]] = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out.extend(_paths(v, (*prefix, k)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*prefix, i))
            out.extend(_paths(v, (*prefix, i)))
    return out


def _get_parent(root: Any, path: tuple[Any, ...]) -> Any:
    node = root
    for k in path[:-1]:
        node = node[k]
    return node


ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True),
    st.text(max_size=8), st.lists(st.integers(-3, 3), max_size=4),
    st.dictionaries(st.text(min_size=1, max_size=5), st.integers(), max_size=2),
)


@st.composite
def mutated_configs(draw: st.DrawFn) -> dict[str, Any]:
    raw = raw_valid()
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(raw)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _get_parent(raw, path)
        key = path[-1]
        kind = draw(st.sampled_from(["delete", "type", "scale", "insert"]))
        if kind == "delete":
            del parent[key]
        elif kind == "type":
            parent[key] = draw(ODD_VALUES)
        elif kind == "scale":
            value = parent[key]
            factor = draw(st.sampled_from([0.0, -1.0, 0.5, 2.0, 10.0, 1e6, -1e-6]))
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                parent[key] = draw(ODD_VALUES)
            else:
                parent[key] = value * factor
        else:
            target = parent if isinstance(parent, dict) else raw
            target[draw(st.text(min_size=1, max_size=6))] = draw(ODD_VALUES)
    return raw


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(raw=mutated_configs())
def test_mutated_configs_never_show_a_traceback(
    tmp_path_factory: pytest.TempPathFactory, raw: dict[str, Any]
) -> None:
    path = tmp_path_factory.mktemp("mut") / "mutated.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    code, out, err = run_cli(["check", str(path)])
    assert "Traceback" not in err + out
    assert code in (0, 2), (code, err)
    if code == 2:
        assert len(err.strip().splitlines()) == 1 and err.startswith("error: "), err
    else:
        assert out.strip().endswith("ok: the config is valid")


def test_a_closed_pipe_is_not_an_error() -> None:
    """``impactpb configs | true``: the reader goes away, the command exits 0 quietly."""
    import subprocess
    import sys

    proc = subprocess.run(
        f"{sys.executable} -m impactpb configs | true", shell=True, capture_output=True,
        text=True, timeout=120,
    )
    assert proc.returncode == 0
    assert "error" not in proc.stderr


def test_view_stopped_by_sigterm_closes_its_viewer(
    tmp_path: Path, fake_viewer: type[FakeViewer], monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGTERM during the replay: the viewer (its meshcat server) is closed, exit 143."""
    import signal

    run_dir = tmp_path / "run"
    code, _, err = run_cli(["run", str(PASSIVE), "--out", str(run_dir), "--no-figures",
                            "--quiet", "--set", "sim.duration=0.2"])
    assert code == 0, err

    def killed(self: FakeViewer, *args: Any, **kwargs: Any) -> int:
        os.kill(os.getpid(), signal.SIGTERM)
        return 1

    monkeypatch.setattr(fake_viewer, "replay", killed)
    before = signal.getsignal(signal.SIGTERM)
    code, _, err = run_cli(["view", str(run_dir), "--delay", "0", "--loop"])
    assert code == 143, err
    (viewer,) = fake_viewer.instances
    assert viewer.closed
    assert signal.getsignal(signal.SIGTERM) == before  # the handler is restored


def test_check_says_when_the_rate_was_picked_by_auto() -> None:
    code, out, err = run_cli(["check", "impactpb/configs/zoo/ur10.yaml"])
    assert code == 0, err
    sim = next(line for line in out.splitlines() if line.startswith("sim:"))
    assert "control rate 1000 Hz (picked by control_rate: auto" in sim
    code, out, _ = run_cli(["check", "paper_2link"])
    sim = next(line for line in out.splitlines() if line.startswith("sim:"))
    assert "control rate 1000 Hz," in sim and "auto" not in sim
