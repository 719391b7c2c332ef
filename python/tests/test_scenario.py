"""dtmr.Scenario: the strict loader's errors as dtmr.InputError (file, line, key), the same ones
the command line prints."""
import numpy as np
import pytest

import dtmr
from conftest import TINY, run_cli


def write(tmp_path, text):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def test_loads_paper_sim(paper_sim):
    s = paper_sim
    assert s.name == "paper_sim"
    assert s.dt == 0.1 and s.horizon_steps == 50
    assert s.failure_names() == ["nominal", "f1", "f2", "f3", "f4", "f5", "unknown"]
    assert s.failure_names(training_only=True)[-1] == "f5"
    assert s.controllers == ["c0", "c1", "c2", "c3", "c4", "c5", "pp"]
    assert s.controller_models["c4"] == "f4"
    assert s.nominal_controller == "c0"
    assert s.goal == (25.0, 0.0)
    np.testing.assert_array_equal(s.start, [0.0, 0.0, 0.0])
    assert s.workspace.shape == (4, 2) and len(s.obstacles) == 4
    assert s.obstacle_names == ["upper block", "lower block", "ledge", "post"]
    assert s.robot["radius"] == 0.3 and s.robot["a_max"] == 0.4 and s.robot["alpha_max"] == 2.0
    assert s.recovery["gamma"] == 0.75 and s.recovery["safety_horizon"] == 2.5
    assert 0 < s.recovery["plausible_alpha"] < 1 and 0 < s.recovery["false_alarm"] < 1
    assert "boundary_radius" not in s.recovery
    assert s.library == s.controllers + ["hold-c3", "stop"]  # recovery.holds: [c3]
    t = s.training
    assert t["episodes"] >= 1 and t["calibration_episodes"] >= 1
    assert len(t["dwell"]) == len(t["stop_dwell"]) == len(t["onset"]) == 2
    assert 0 <= t["stop_probability"] <= 1
    assert len(s.digest) == 64
    assert s.reference.shape[1] == 2


def test_parse_equals_load(tiny):
    again = dtmr.Scenario.parse(TINY.read_text(), str(TINY))
    assert again.digest == tiny.digest and again.controllers == tiny.controllers


def line_of(text, needle):
    """1-based line of the last line holding `needle`."""
    return max(i for i, l in enumerate(text.splitlines(), 1) if needle in l)


@pytest.mark.parametrize("edit, key, needle", [
    (("dt: 0.1", "dt: 0.1\nspeed: 3"), "speed", "speed: 3"),                 # unknown key
    (("v_max: 1.2", "v_max: fast"), "robot.v_max", "v_max: fast"),           # wrong type
    (("duration: 16.0", "duration: .inf"), "duration", "duration: .inf"),    # non-finite
    (("omega_max: 1.0}", "omega_max: 1.0, mass: 3}"), "robot.mass", "mass: 3"),  # nested
    (("goal_tolerance: 0.4", "goal_tolerance: 0.4\ndt: 0.2"), "dt", "dt: 0.2"),  # duplicate
])
def test_bad_scenario_raises_input_error_with_file_line_key(tmp_path, edit, key, needle):
    text = TINY.read_text().replace(*edit, 1)
    line = line_of(text, needle)
    path = write(tmp_path, text)
    with pytest.raises(dtmr.InputError) as info:
        dtmr.Scenario.load(path)
    e = info.value
    assert isinstance(e, ValueError)
    assert e.file == str(path) and e.key == key and e.line == line, str(e)
    assert e.reason and str(e).startswith(f"{path}:{line}:")
    # The command line refuses the file with the same one-line message and exit code 2.
    cli = run_cli("simulate", "--scenario", path, "--out", tmp_path / "out", check=False)
    assert cli.returncode == 2 and str(e) in cli.stderr


def test_missing_file(tmp_path):
    with pytest.raises(dtmr.InputError) as info:
        dtmr.Scenario.load(tmp_path / "absent.yaml")
    assert info.value.file == str(tmp_path / "absent.yaml")


def test_invalid_map_is_an_input_error(tmp_path):
    # A clockwise obstacle (the loader validates polygons exactly).
    text = TINY.read_text().replace("[[4.5, -3.0], [7.5, -3.0], [7.5, -2.2], [4.5, -2.2]]",
                                    "[[4.5, -2.2], [7.5, -2.2], [7.5, -3.0], [4.5, -3.0]]")
    with pytest.raises(dtmr.InputError) as info:
        dtmr.Scenario.load(write(tmp_path, text))
    assert "obstacles" in info.value.key


def test_stop_is_a_reserved_controller_name(tmp_path):
    text = TINY.read_text().replace("  cs: {type: mpc, model: steer",
                                    "  stop: {type: mpc, model: steer", 1)
    with pytest.raises(dtmr.InputError, match="stop") as info:
        dtmr.Scenario.load(write(tmp_path, text))
    assert info.value.file == str(tmp_path / "bad.yaml")
