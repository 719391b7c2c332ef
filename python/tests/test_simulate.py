"""dtmr.simulate: an episode's arrays equal `dtmr simulate`'s trajectory.csv for the same seed."""
import json

import numpy as np
import pytest

import dtmr
from conftest import SOURCE_DIR, TINY, read_csv, run_cli, ticks_during_long


@pytest.fixture(scope="module")
def episode_and_cli(tiny, tmp_path_factory):
    out = tmp_path_factory.mktemp("simulate")
    run_cli("simulate", "--scenario", TINY, "--failure", "wind", "--seed", 3, "--out", out)
    return dtmr.simulate(tiny, failure="wind", seed=3), out


def test_arrays_equal_the_cli_csv(episode_and_cli):
    ep, out = episode_and_cli
    header, rows = read_csv(out / "trajectory.csv")
    col = {name: i for i, name in enumerate(header)}
    num = lambda name: np.array([float(r[col[name]]) if r[col[name]] else np.nan for r in rows])
    assert len(ep) == len(rows) > 10
    # Round-trip formatting: the CSV's numbers are the exact doubles.
    np.testing.assert_array_equal(ep.t, num("t"))
    np.testing.assert_array_equal(ep.trajectory, np.column_stack([num("x"), num("y"),
                                                                   num("theta")]))
    np.testing.assert_array_equal(ep.inputs, np.column_stack([num("v"), num("omega")]))
    np.testing.assert_array_equal(ep.observed, np.column_stack(
        [num("obs_x"), num("obs_y"), num("obs_theta")]))
    np.testing.assert_array_equal(ep.predicted, np.column_stack(
        [num("pred_x"), num("pred_y"), num("pred_theta")]))
    np.testing.assert_array_equal(ep.clearance, num("clearance"))
    assert list(ep.controller) == [r[col["controller"]] for r in rows]
    assert list(ep.status) == [r[col["status"]] for r in rows]
    np.testing.assert_array_equal(ep.fail_safe, num("fail_safe").astype(bool))
    assert ep.trajectory_csv() == (out / "trajectory.csv").read_text()
    assert ep.summary() == json.loads((out / "summary.json").read_text())


def test_plans_and_outcome(episode_and_cli, tiny):
    ep, _ = episode_and_cli
    n, N = len(ep), tiny.horizon_steps
    assert ep.plans.shape == (n, N + 1, 3) and ep.plans.dtype == np.float64
    usable = ep.plan_lengths == N + 1
    assert usable.all()
    np.testing.assert_array_equal(ep.plans[:, 1, :], ep.predicted)
    np.testing.assert_array_equal(ep.plans[:, 0, :], ep.observed)  # planned from the observation
    assert ep.fine_path.shape == (n * tiny.substeps + 1, 3)
    assert ep.policy == "none" and ep.failure == "wind" and ep.seed == 3
    assert ep.decisions == []
    assert ep.reached_goal == (ep.time_to_goal is not None)
    assert ep.collided == (ep.collision_time is not None)
    summary = ep.summary()
    assert ep.ended_stuck == summary["ended_stuck"] and ep.ended_stuck is False  # a fixed controller
    assert ep.lap_path_errors == []  # not a patrol


def test_same_seed_same_episode_other_seed_differs(tiny, episode_and_cli):
    ep, _ = episode_and_cli
    again = dtmr.simulate(tiny, failure="wind", seed=3)
    np.testing.assert_array_equal(again.trajectory, ep.trajectory)
    other = dtmr.simulate(tiny, failure="wind", seed=4)
    assert not np.array_equal(other.trajectory[:10], ep.trajectory[:10])


def test_options(tiny):
    short = dtmr.simulate(tiny, failure="steer", controller="cs", onset=0.0, duration=2.0, seed=1)
    assert len(short) == 20 and set(short.controller) == {"cs"}


def test_write_matches_cli_files(episode_and_cli, tmp_path):
    ep, out = episode_and_cli
    ep.write(tmp_path)
    for f in ("trajectory.csv", "summary.json"):
        assert (tmp_path / f).read_text() == (out / f).read_text(), f
    assert (tmp_path / "trajectory.svg").exists()


def test_bad_names(tiny):
    with pytest.raises(dtmr.InputError, match="unknown failure 'gale'"):
        dtmr.simulate(tiny, failure="gale")
    with pytest.raises(dtmr.InputError, match="c9"):
        dtmr.simulate(tiny, controller="c9")


def test_plant_matches_the_runner(tiny, episode_and_cli):
    # The runner's loop from Python: the same plant, the same seed, the CLI's inputs.
    ep, _ = episode_and_cli
    plant = dtmr.Plant(tiny, failure="wind", seed=3)
    for k in range(len(ep)):
        assert plant.time == ep.t[k]
        np.testing.assert_array_equal(plant.state, ep.trajectory[k])
        np.testing.assert_array_equal(plant.observe(), ep.observed[k])
        fine = plant.step(ep.inputs[k])
        assert fine.shape == (tiny.substeps + 1, 3)
        np.testing.assert_array_equal(plant.applied, ep.inputs[k])
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        plant.step([1.0, 0.0, 0.0])
    with pytest.raises(TypeError, match="real numbers"):
        plant.step(["fast", "left"])


def test_simulate_releases_the_gil():
    # While one thread simulates, another keeps running Python. One long call: the ellipse
    # patrol for 300 s instead of 75 s (about 13 laps, 3000 periods), longer on a fast machine.
    text = (SOURCE_DIR / "scenarios" / "jackal_ellipse.yaml").read_text()
    assert "duration: 75.0" in text

    def patrol(scale):
        longer = text.replace("duration: 75.0", f"duration: {300.0 * scale}")
        scenario = dtmr.Scenario.parse(longer, "patrol.yaml")
        return lambda: dtmr.simulate(scenario, seed=1)

    ticks, seconds = ticks_during_long(patrol, 0.3)
    assert seconds > 0.3, "the call is too short to tell"
    assert ticks >= 10, f"{ticks} ticks during a {seconds:.2f} s call"
