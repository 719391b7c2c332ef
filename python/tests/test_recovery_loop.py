"""dtmr.RecoveryLoop driven from a Python loop (once per period, as a robot's node would) makes
the same decisions as `dtmr run` for the same seed; dtmr.run writes the same run directory. The
loop runs on the corridor model that the ctest fixture trains for the C++ recovery tests."""
import csv
import io

import numpy as np
import pytest

import dtmr
from conftest import CORRIDOR, TINY, TINY_ALPHA, TRAIN_ARGS, read_csv, run_cli

SEED = 5
RULES = {"confident", "reset_lowest_eta", "lowest_worst_case", "dwell", "fail_safe", "fallback",
         "no_safe_action", "detection", "warmup"}


def without_seconds(text):
    """decisions.csv without its wall-time column."""
    rows = list(csv.reader(io.StringIO(text)))
    k = rows[0].index("seconds")
    return [r[:k] + r[k + 1:] for r in rows]


_runs = {}


def cli_run_dir(scenario_path, model_dir, tmp_path_factory, policy, uncertainty, *extra):
    """`dtmr run` under the wind failure with plans.csv, once per set of arguments."""
    key = (str(scenario_path), str(model_dir), policy, uncertainty) + tuple(map(str, extra))
    if key not in _runs:
        out = tmp_path_factory.mktemp("run")
        run_cli("run", "--scenario", scenario_path, "--model", model_dir, "--failure", "wind",
                "--policy", policy, "--uncertainty", uncertainty, "--seed", SEED, "--plans",
                *extra, "--out", out)
        _runs[key] = out
    return _runs[key]


@pytest.fixture(scope="module", params=[("full", "knn"), ("full", "boundary"), ("dt-only", "knn")],
                ids=lambda p: "-".join(p))
def cli_run(request, corridor_model_dir, tmp_path_factory):
    policy, uncertainty = request.param
    return policy, uncertainty, cli_run_dir(CORRIDOR, corridor_model_dir, tmp_path_factory,
                                            policy, uncertainty)


def drive(scenario, model, policy, uncertainty, steps, **options):
    """The robot loop in Python: observe, act, apply, report the applied input; `steps`
    periods."""
    loop = dtmr.RecoveryLoop(scenario, model, policy=policy, uncertainty=uncertainty, **options)
    plant = dtmr.Plant(scenario, failure="wind", seed=SEED)
    states, records = [], []
    for _ in range(steps):
        states.append(plant.state)
        action, decision = loop.act(plant.observe(), plant.time)
        records.append(decision)
        plant.step(action["input"])
        loop.notify_applied(plant.applied)
    return loop, np.array(states), records


def numbers(text):
    return [None if v == "-" else float(v) for v in text.split(";")] if text else []


def check_record_against_cell(rec, cell, loop):
    """The record (a dict) against its decisions.csv row, column by column: every column of the
    current header is compared (but the wall time), so a new column fails here until it is."""
    def col(name):
        unchecked.discard(name)
        return cell[name]

    unchecked = set(cell) - {"seconds"}
    cells = lambda text: text.replace(",", " ")   # how the CSV writes free text (recovery_loop.cpp)
    joined = lambda names: ";".join(cells(n) for n in names)
    assert float(col("t")) == rec["t"]
    assert rec["evidence"] == col("evidence") in ("fresh", "held", "none")
    assert cells(rec["evidence_note"]) == col("evidence_note")
    assert rec["chosen"] == col("chosen") and rec["detection"] == col("detection")
    assert rec["tree_detection"] == col("tree_detection")
    assert cells(rec["explanation"]) == col("explanation")
    assert joined(rec["plausible"]) == col("plausible")
    assert joined(rec["candidates"]) == col("candidates")
    assert joined(rec["safe"]) == col("safe")
    assert joined(rec["unsafe"]) == col("unsafe_why")
    assert rec["rule"] == col("rule") and rec["rule"] in RULES
    assert rec["stopped"] == (col("stopped") == "1") and rec["reset"] == (col("reset") == "1")
    assert cells(rec["stop_verdict"]) == col("stop_verdict") and rec["status"] == col("status")
    clear = col("clear_steps")
    assert rec["clear_steps"] == (int(clear) if clear else None)
    assert (rec["clear_steps"] is not None) == (rec["rule"] == "no_safe_action")
    assert list(rec["confidences"]) == loop.confidence_names
    for name, value in rec["confidences"].items():
        assert float(col(f"conf_{name}")) == value
    assert list(rec["worst_case"]) == rec["candidates"] == list(rec["latest_eta"])
    assert numbers(col("worst_case")) == list(rec["worst_case"].values())
    assert numbers(col("latest_eta")) == list(rec["latest_eta"].values())
    alpha = [col("alpha_dx"), col("alpha_dy"), col("alpha_dtheta")]
    if rec["evidence"] == "fresh":
        assert rec["alpha"].shape == (3,) and rec["eta"] == pytest.approx(
            np.linalg.norm(rec["alpha"]), rel=1e-12)
        assert [float(a) for a in alpha] == list(rec["alpha"]) and float(col("eta")) == rec["eta"]
        assert rec["alpha_controller"] in loop.controllers
    else:
        assert rec["alpha"] is None and rec["eta"] is None and alpha == ["", "", ""]
        assert col("eta") == ""
    assert rec["alpha_controller"] == col("alpha_controller")
    assert not unchecked, f"decisions.csv columns not compared: {sorted(unchecked)}"


def test_python_loop_makes_the_cli_decisions(cli_run, corridor, corridor_model):
    policy, uncertainty, out = cli_run
    header, rows = read_csv(out / "trajectory.csv")
    loop, states, records = drive(corridor, corridor_model, policy, uncertainty, len(rows))
    assert without_seconds(loop.decisions_csv()) == \
        without_seconds((out / "decisions.csv").read_text())
    cli_states = np.array([[float(r[header.index(k)]) for k in ("x", "y", "theta")] for r in rows])
    np.testing.assert_array_equal(states, cli_states)
    # The records as dicts, against the CSV's cells.
    dheader, decision_rows = read_csv(out / "decisions.csv")
    for rec, row in zip(records, decision_rows):
        check_record_against_cell(rec, dict(zip(dheader, row)), loop)
    assert [(d["t"], d["chosen"]) for d in loop.decisions] == \
        [(d["t"], d["chosen"]) for d in records]
    assert loop.periods == len(rows)
    # The evidence is held across switches: the period after a switch that follows the first
    # fresh window holds the last clean evidence.
    evidence = [d["evidence"] for d in records]
    first_fresh = evidence.index("fresh")
    for k in range(first_fresh + 1, len(records) - 1):
        if records[k]["chosen"] != records[k - 1]["chosen"]:
            assert evidence[k + 1] == "held", k


def test_in_memory_model_decides_like_the_saved_one(tiny, tiny_model_dir, tmp_path_factory):
    # The thin tiny model (two calibration episodes per label) at miscoverage 0.5.
    policy, uncertainty = "full", "knn"
    out = cli_run_dir(TINY, tiny_model_dir, tmp_path_factory, policy, uncertainty,
                      "--plausible-alpha", TINY_ALPHA)
    trained = dtmr.train(tiny, threads=2, **TRAIN_ARGS)
    _, rows = read_csv(out / "trajectory.csv")
    loop, _, _ = drive(tiny, trained, policy, uncertainty, len(rows), plausible_alpha=TINY_ALPHA)
    assert without_seconds(loop.decisions_csv()) == \
        without_seconds((out / "decisions.csv").read_text())


def test_run_writes_the_cli_run_directory(cli_run, corridor, corridor_model, tmp_path):
    policy, uncertainty, out = cli_run
    ep = dtmr.run(corridor, corridor_model, failure="wind", policy=policy,
                  uncertainty=uncertainty, seed=SEED)
    assert ep.trajectory_csv() == (out / "trajectory.csv").read_text()
    assert ep.plans_csv() == (out / "plans.csv").read_text()
    assert len(ep.decisions) == len(ep)
    ep.write(tmp_path, plans=True)
    for f in ("trajectory.csv", "plans.csv"):
        assert (tmp_path / f).read_text() == (out / f).read_text(), f
    assert without_seconds((tmp_path / "decisions.csv").read_text()) == \
        without_seconds((out / "decisions.csv").read_text())
    for f in ("summary.json", "decisions.svg", "confidence.svg", "trajectory.svg"):
        assert (tmp_path / f).exists(), f


def test_policy_none_and_bad_options(corridor, corridor_model, tiny, tiny_model):
    ep = dtmr.run(corridor, None, failure="wind", policy="none", seed=SEED, duration=1.0)
    assert ep.policy == "none" and ep.decisions == []
    with pytest.raises(ValueError, match="policy"):
        dtmr.RecoveryLoop(corridor, corridor_model, policy="none")
    with pytest.raises(ValueError, match="uncertainty"):
        dtmr.RecoveryLoop(corridor, corridor_model, uncertainty="guess")
    with pytest.raises(ValueError, match="gale"):
        dtmr.RecoveryLoop(corridor, corridor_model, add_failures=["gale"])
    with pytest.raises(ValueError, match="plausible_alpha"):
        dtmr.RecoveryLoop(corridor, corridor_model, plausible_alpha=1.5)
    with pytest.raises(ValueError, match="needs a model"):
        dtmr.run(corridor, None, policy="full")
    # Too few calibration windows for the miscoverage: refused, naming the file.
    with pytest.raises(dtmr.InputError, match="calibration") as info:
        dtmr.RecoveryLoop(tiny, tiny_model, plausible_alpha=0.05)
    assert info.value.file.endswith("calibration.json")
    loop = dtmr.RecoveryLoop(corridor, corridor_model)
    with pytest.raises(ValueError, match="before the first act"):
        loop.notify_applied([0.0, 0.0])
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        loop.act([0.0, 0.0], 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        loop.act([0.0, np.inf, 0.0], 0.0)
    action, decision = loop.act(corridor.start, 0.0)
    assert action["input"].shape == (2,) and action["plan"].shape == (corridor.horizon_steps + 1, 3)
    # No evidence yet: every failure is plausible.
    assert decision["evidence"] == "none" and decision["alpha"] is None
    assert decision["plausible"] == corridor_model.failures
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        loop.notify_applied([0.0, 0.0, 0.0])
    loop.notify_applied(action["input"])
    with pytest.raises(ValueError, match="already acted"):
        loop.run_episode(failure="wind")
    # Before the first clean window dt-only keeps the nominal controller (from an observed start:
    # from the exact start [0, 0, 0] the nominal SQP stops at its iteration limit, and the loop
    # then deploys the stop).
    dt_only = dtmr.RecoveryLoop(corridor, corridor_model, policy="dt-only")
    _, decision = dt_only.act(dtmr.Plant(corridor, failure="wind", seed=SEED).observe(), 0.0)
    assert decision["rule"] == "warmup" and decision["chosen"] == corridor.nominal_controller


def test_keep_decisions_off_still_returns_each_record(corridor, corridor_model):
    kept, _, records = drive(corridor, corridor_model, "full", "knn", 12)
    loop, _, streamed = drive(corridor, corridor_model, "full", "knn", 12, keep_decisions=False)
    assert loop.decisions == [] and loop.periods == 12
    assert [(d["t"], d["chosen"], d["rule"]) for d in streamed] == \
        [(d["t"], d["chosen"], d["rule"]) for d in records]
    assert list(loop.confidences) == loop.confidence_names == corridor.controllers
    assert loop.controllers == corridor.library
    assert loop.confidences == kept.confidences


def test_loop_outlives_its_python_references(corridor_model_dir):
    # The loop keeps the scenario and the model alive (the C++ loop holds references to both).
    loop = dtmr.RecoveryLoop(dtmr.Scenario.load(CORRIDOR), dtmr.Model.load(corridor_model_dir))
    import gc
    gc.collect()
    ep = loop.run_episode(failure="wind", seed=1, duration=1.5)
    assert len(ep) == 15 and len(ep.decisions) == 15


def test_a_loop_that_ran_an_episode_does_not_act(corridor, corridor_model):
    loop = dtmr.RecoveryLoop(corridor, corridor_model)
    loop.run_episode(failure="wind", seed=1, duration=0.5)
    with pytest.raises(ValueError, match="ran an episode"):
        loop.act(corridor.start, 0.0)
    with pytest.raises(ValueError, match="ran an episode"):
        loop.notify_applied([0.0, 0.0])


def test_concurrent_calls_on_one_loop_are_serialised(corridor, corridor_model):
    # act() releases the GIL; two threads on one loop must not race inside it.
    import threading
    loop = dtmr.RecoveryLoop(corridor, corridor_model)
    errors = []

    def work(offset):
        try:
            for k in range(10):
                loop.act(corridor.start, 0.1 * (2 * k + offset))
        except Exception as e:          # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(loop.decisions) == 20
