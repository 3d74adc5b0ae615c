"""Runs and configs that cannot be right say so (issue 12, items 4-5)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from impactpb.config import load_experiment
from impactpb.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "impactpb", *args], capture_output=True,
                          text=True, cwd=ROOT, check=False)


def test_a_run_with_no_impact_exits_1_with_one_line(tmp_path: Path) -> None:
    res = _cli("run", "paper_2link", "--out", str(tmp_path / "r"), "--no-figures",
               "--set", "reference.period=0.085", "--set", "reference.overrun=0.015",
               "--set", "sim.duration=1")
    assert res.returncode == 1, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error: no impact in 1 s")]
    assert len(lines) == 1 and "Td + Ts = 0.1 s" in lines[0]
    assert (tmp_path / "r" / "metrics.json").exists()  # the outputs are kept


def test_a_short_run_before_the_first_impact_is_not_an_error(tmp_path: Path) -> None:
    res = _cli("run", "paper_2link", "--out", str(tmp_path / "r"), "--no-figures", "--quiet",
               "--set", "sim.duration=0.5")
    assert res.returncode == 0, res.stderr


def test_misspelled_gain_keeps_its_did_you_mean() -> None:
    """kp is no longer required (gains: auto), so 'kpp' is reported as itself."""
    with pytest.raises(ConfigError, match=r"controller\.kpp: unknown key \(did you mean 'kp'"):
        load_experiment("paper_2link", overrides=["controller.kpp=[25, 4]",
                                                  "controller.kp=null"])


def test_config_locked_joints_add_to_the_arm_default() -> None:
    exp = load_experiment("ur5_hammer_table", overrides=[
        "robot.example_robot_data=so101", "robot.tip_frame=null",
        "robot.locked_joints=[wrist_roll]", "robot.damping=null"])
    robot = exp.build_robot()
    assert set(robot.locked_joints) == {"gripper", "wrist_roll"}
    replaced = load_experiment("ur5_hammer_table", overrides=[
        "robot.example_robot_data=so101", "robot.tip_frame=null",
        "robot.locked_joints=[wrist_roll]", "robot.locked_joints_replace=true",
        "robot.damping=null"]).build_robot()
    assert set(replaced.locked_joints) == {"wrist_roll"}


PAPER = ROOT / "impactpb" / "configs" / "paper_2link.yaml"


def _misspelled(tmp_path: Path, old: str, new: str) -> tuple[Path, int]:
    """The paper config with one line's key misspelled, and that line's number (1-based)."""
    lines = PAPER.read_text().splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith(old))
    lines[row] = new + lines[row][len(old):]
    path = tmp_path / "typo.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path, row + 1


@pytest.mark.parametrize(("old", "new", "field", "hint"), [
    ("controller:", "controler:", "controler", "controller"),
    ("  period:", "  periodd:", "reference.periodd", "period"),
    ("  tip_frame:", "  tip_fram:", "robot.tip_fram", "tip_frame"),
])
def test_misspelled_required_key_keeps_its_did_you_mean_and_line(
        tmp_path: Path, old: str, new: str, field: str, hint: str) -> None:
    """A required key misspelled is reported as the unknown key, not as 'missing'."""
    path, line = _misspelled(tmp_path, old, new)
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    err = info.value
    assert err.field == field
    assert f"did you mean {hint!r}?" in err.message
    assert f"(typo.yaml, line {line})" in err.message


def test_period_too_short_for_the_stroke_fails_at_build() -> None:
    """The paper arm at Td = 0.05 s strikes nothing (the PD follows < 1.6 % of the stroke)."""
    exp = load_experiment("paper_2link", overrides=["reference.period=0.05",
                                                    "reference.overrun=0.015"])
    with pytest.raises(ConfigError, match=r"Td = 0.05 s is too short for the stroke: joint "
                                          r"joint1's .* lengthen reference.period to >= 0.079"
                       ) as info:
        exp.build()
    assert info.value.field == "reference.period"
    # 0.1 s is followed (150 impacts in 15 s): not refused
    load_experiment("paper_2link", overrides=["reference.period=0.1",
                                              "reference.overrun=0.03"]).build()
