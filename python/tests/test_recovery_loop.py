"""dtmr.RecoveryLoop driven from a Python loop (once per period, as a robot's node would) makes
the same decisions as `dtmr run` for the same seed; dtmr.run writes the same run directory."""
import csv
import io

import numpy as np
import pytest

import dtmr
from conftest import TINY, TRAIN_ARGS, read_csv, run_cli

SEED = 5


def without_seconds(text):
    """decisions.csv without its wall-time column."""
    rows = list(csv.reader(io.StringIO(text)))
    k = rows[0].index("seconds")
    return [r[:k] + r[k + 1:] for r in rows]


_runs = {}


def cli_run_dir(model_dir, tmp_path_factory, policy, uncertainty):
    """`dtmr run` of the tiny model under the wind failure, once per (policy, uncertainty)."""
    if (policy, uncertainty) not in _runs:
        out = tmp_path_factory.mktemp("run")
        run_cli("run", "--scenario", TINY, "--model", model_dir, "--failure", "wind",
                "--policy", policy, "--uncertainty", uncertainty, "--seed", SEED, "--out", out)
        _runs[policy, uncertainty] = out
    return _runs[policy, uncertainty]


@pytest.fixture(scope="module", params=[("full", "knn"), ("full", "boundary"), ("dt-only", "knn")],
                ids=lambda p: "-".join(p))
def cli_run(request, tiny_model_dir, tmp_path_factory):
    policy, uncertainty = request.param
    return policy, uncertainty, cli_run_dir(tiny_model_dir, tmp_path_factory, policy, uncertainty)


def drive(scenario, model, policy, uncertainty, steps):
    """The robot loop in Python: observe, act, apply; `steps` periods."""
    loop = dtmr.RecoveryLoop(scenario, model, policy=policy, uncertainty=uncertainty)
    plant = dtmr.Plant(scenario, failure="wind", seed=SEED)
    states, records = [], []
    for _ in range(steps):
        states.append(plant.state)
        action, decision = loop.act(plant.observe(), plant.time)
        records.append(decision)
        plant.step(action["input"])
    return loop, np.array(states), records


def test_python_loop_makes_the_cli_decisions(cli_run, tiny, tiny_model):
    policy, uncertainty, out = cli_run
    header, rows = read_csv(out / "trajectory.csv")
    loop, states, records = drive(tiny, tiny_model, policy, uncertainty, len(rows))
    assert without_seconds(loop.decisions_csv()) == \
        without_seconds((out / "decisions.csv").read_text())
    cli_states = np.array([[float(r[header.index(k)]) for k in ("x", "y", "theta")] for r in rows])
    np.testing.assert_array_equal(states, cli_states)
    # The records as dicts, against the CSV's cells.
    _, decision_rows = read_csv(out / "decisions.csv")
    dheader = read_csv(out / "decisions.csv")[0]
    for rec, row in zip(records, decision_rows):
        cell = dict(zip(dheader, row))
        assert rec["chosen"] == cell["chosen"] and rec["detection"] == cell["detection"]
        assert ";".join(rec["plausible"]) == cell["plausible"]
        assert ";".join(rec["safe"]) == cell["safe"] and rec["rule"] == cell["rule"]
        assert rec["fail_safe"] == (cell["fail_safe"] == "1")
        assert list(rec["confidences"]) == loop.controllers
        assert rec["alpha"].shape == (3,)
    assert [(d["t"], d["chosen"]) for d in loop.decisions] == \
        [(d["t"], d["chosen"]) for d in records]


def test_in_memory_model_decides_like_the_saved_one(tiny, tiny_model_dir, tmp_path_factory):
    policy, uncertainty = "full", "knn"
    out = cli_run_dir(tiny_model_dir, tmp_path_factory, policy, uncertainty)
    trained = dtmr.train(tiny, threads=2, **TRAIN_ARGS)
    _, rows = read_csv(out / "trajectory.csv")
    loop, _, _ = drive(tiny, trained, policy, uncertainty, len(rows))
    assert without_seconds(loop.decisions_csv()) == \
        without_seconds((out / "decisions.csv").read_text())


def test_run_writes_the_cli_run_directory(cli_run, tiny, tiny_model, tmp_path):
    policy, uncertainty, out = cli_run
    ep = dtmr.run(tiny, tiny_model, failure="wind", policy=policy, uncertainty=uncertainty,
                  seed=SEED)
    assert ep.trajectory_csv() == (out / "trajectory.csv").read_text()
    assert len(ep.decisions) == len(ep)
    ep.write(tmp_path)
    assert (tmp_path / "trajectory.csv").read_text() == (out / "trajectory.csv").read_text()
    assert without_seconds((tmp_path / "decisions.csv").read_text()) == \
        without_seconds((out / "decisions.csv").read_text())
    for f in ("summary.json", "decisions.svg", "confidence.svg", "trajectory.svg"):
        assert (tmp_path / f).exists(), f


def test_policy_none_and_bad_options(tiny, tiny_model):
    ep = dtmr.run(tiny, None, failure="wind", policy="none", seed=SEED, duration=1.0)
    assert ep.policy == "none" and ep.decisions == []
    with pytest.raises(ValueError, match="policy"):
        dtmr.RecoveryLoop(tiny, tiny_model, policy="none")
    with pytest.raises(ValueError, match="uncertainty"):
        dtmr.RecoveryLoop(tiny, tiny_model, uncertainty="guess")
    with pytest.raises(dtmr.InputError, match="gale"):
        dtmr.RecoveryLoop(tiny, tiny_model, add_failures=["gale"])
    with pytest.raises(ValueError, match="needs a model"):
        dtmr.run(tiny, None, policy="full")
    loop = dtmr.RecoveryLoop(tiny, tiny_model)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        loop.act([0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        loop.act([0.0, np.inf, 0.0], 0.0)
    action, decision = loop.act(tiny.start, 0.0)
    assert action["input"].shape == (2,) and action["plan"].shape == (tiny.horizon_steps + 1, 3)
    assert decision["warmup"] and decision["rule"] == "warmup"
    with pytest.raises(ValueError, match="already acted"):
        loop.run_episode(failure="wind")


def test_loop_outlives_its_python_references(tiny_model_dir, tiny_path):
    # The loop keeps the scenario and the model alive (the C++ loop holds references to both).
    loop = dtmr.RecoveryLoop(dtmr.Scenario.load(tiny_path), dtmr.Model.load(tiny_model_dir))
    import gc
    gc.collect()
    ep = loop.run_episode(failure="wind", seed=1, duration=1.5)
    assert len(ep) == 15


def test_a_loop_that_ran_an_episode_does_not_act(tiny, tiny_model):
    loop = dtmr.RecoveryLoop(tiny, tiny_model)
    loop.run_episode(failure="wind", seed=1, duration=0.5)
    with pytest.raises(ValueError, match="ran an episode"):
        loop.act(tiny.start, 0.0)


def test_concurrent_calls_on_one_loop_are_serialised(tiny, tiny_model):
    # act() releases the GIL; two threads on one loop must not race inside it.
    import threading
    loop = dtmr.RecoveryLoop(tiny, tiny_model)
    errors = []

    def work(offset):
        try:
            for k in range(10):
                loop.act(tiny.start, 0.1 * (2 * k + offset))
        except Exception as e:          # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(loop.decisions) == 20
