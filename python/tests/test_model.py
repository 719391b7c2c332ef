"""dtmr.train and dtmr.Model: the same model as `dtmr train` for the same arguments; save/load;
the calibration data; bad model directories; the GIL released while training."""
import json

import numpy as np
import pytest

import dtmr
from conftest import TINY, TRAIN_ARGS, run_cli, ticks_during

# Every file `dtmr train` writes (recovery::WriteModel), manifest.json aside.
MODEL_FILES = ("samples.csv", "calibration.csv", "windows.csv", "tree.json", "bounds.json",
               "bounds-max.json", "bounds-conformal.json", "bounds-joint-conformal.json",
               "calibration.json")


@pytest.fixture(scope="module")
def cli_model_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_model")
    run_cli("train", "--scenario", TINY, "--out", out, "--episodes", TRAIN_ARGS["episodes"],
            "--calibration-episodes", TRAIN_ARGS["calibration_episodes"],
            "--seed", TRAIN_ARGS["seed"], "--bounds", TRAIN_ARGS["bounds"], "--threads", 2)
    return out


def manifest_without_time(directory):
    m = json.loads((directory / "manifest.json").read_text())
    m.pop("training_seconds")
    return m


def test_python_training_writes_what_the_cli_writes(tiny_model_dir, cli_model_dir):
    for f in MODEL_FILES:
        assert (tiny_model_dir / f).read_text() == (cli_model_dir / f).read_text(), f
    assert manifest_without_time(tiny_model_dir) == manifest_without_time(cli_model_dir)


def test_model_contents(tiny_model, tiny):
    m = tiny_model
    assert m.controllers == ["c0", "cw", "cs", "stop"] == tiny.library
    assert m.failures == ["nominal", "wind", "steer"]
    assert m.horizon_steps == tiny.horizon_steps and m.deviation_steps == 5
    assert m.bounds_estimator == "max" and m.bounds_frame == "axes"
    samples = m.samples
    assert len(samples) == len(m.deltas) > 100 and samples.X.shape == (len(samples), 3)
    assert m.median_delta == np.sort(m.deltas)[len(m.deltas) // 2]
    for controller in ("cw", "stop"):          # the stop has tubes of its own
        sx, sy = m.sigma(controller, "wind")
        assert sx.shape == sy.shape == (tiny.horizon_steps + 1,) and (sx >= 0).all()
    with pytest.raises(KeyError, match="c9"):
        m.sigma("c9", "wind")
    tree = m.tree
    assert isinstance(tree, dtmr.trees.DecisionTree)
    assert list(tree.classes_) == m.failures and tree.controllers_ == m.controllers
    # The model's tree, on its own samples, with the model's own kNN scheme.
    codes = samples.controller
    pred = tree.predict(samples.X, controller=codes)
    assert np.mean(pred == tree.classes_[samples.y]) > 0.5
    knn = tree.perturbation_set(samples.X[:50], controller=codes[:50], neighbors=5)
    np.testing.assert_array_equal(knn.delta, m.deltas[knn.nearest_sample])


def test_calibration_data(tiny_model, tiny_model_dir):
    m = tiny_model
    doc = json.loads(m.calibration_json())
    assert doc == json.loads((tiny_model_dir / "calibration.json").read_text())
    assert doc["version"] == 2
    counts = []
    for scheme in ("knn", "boundary"):
        q = m.plausible_thresholds(scheme, 0.5)
        assert list(q) == m.controllers and all(list(r) == m.failures for r in q.values())
        for c in m.controllers:
            for y in m.failures:
                s = m.calibration_scores(scheme, c, y)
                assert s.ndim == 1 and (np.diff(s) >= 0).all() and (s >= 0).all()
                counts.append(len(s))
                # The conformal rank ceil((n + 1)(1 - a)) at a = 0.5; +inf with too few scores.
                rank = int(np.ceil((len(s) + 1) * 0.5))
                assert q[c][y] == (s[rank - 1] if 1 <= rank <= len(s) else np.inf)
    # At most one window per calibration episode and cell (an episode's windows before its
    # onset are nominal ones): at most the 3 x 2 calibration episodes.
    assert 0 < max(counts) <= 3 * TRAIN_ARGS["calibration_episodes"]
    assert m.calibration_windows_of_the_rarest_label >= 1
    with pytest.raises(ValueError, match="alpha"):
        m.plausible_thresholds("knn", 1.0)
    with pytest.raises(ValueError, match="uncertainty"):
        m.calibration_scores("guess", "c0", "wind")
    with pytest.raises(KeyError, match="gale"):
        m.calibration_scores("knn", "c0", "gale")


def test_in_memory_model_equals_reloaded(tiny, tiny_model_dir, tmp_path):
    trained = dtmr.train(tiny, threads=1, **TRAIN_ARGS)   # threads do not change the model
    assert trained.manifest is None and trained.directory == ""
    t = trained.training
    assert t["fit_episodes"] == 3 * TRAIN_ARGS["episodes"]
    assert t["calibration_episodes"] == 3 * TRAIN_ARGS["calibration_episodes"]
    assert t["samples"] == len(trained.samples) and t["nominal_weight"] >= 1
    trained.save(tmp_path)
    for f in MODEL_FILES:
        assert (tmp_path / f).read_text() == (tiny_model_dir / f).read_text(), f
    loaded = dtmr.Model.load(tmp_path)
    assert loaded.training is None and loaded.directory == str(tmp_path)
    assert loaded.manifest["nominal_weight"] == t["nominal_weight"]
    assert loaded.manifest["fit_episodes"] == t["fit_episodes"]
    np.testing.assert_array_equal(trained.deltas, loaded.deltas)
    assert trained.median_delta == loaded.median_delta
    assert trained.calibration_json() == loaded.calibration_json()
    # A loaded model saves the files it was loaded from.
    loaded.save(tmp_path / "copy")
    for f in MODEL_FILES + ("manifest.json",):
        assert (tmp_path / "copy" / f).read_bytes() == (tmp_path / f).read_bytes(), f


def test_bad_model_directories(tiny, tiny_model_dir, tmp_path, paper_sim):
    with pytest.raises(dtmr.InputError, match="model directory not found"):
        dtmr.Model.load(tmp_path / "absent")
    broken = tmp_path / "broken"
    broken.mkdir()
    for f in MODEL_FILES:
        (broken / f).write_bytes((tiny_model_dir / f).read_bytes())
    (broken / "manifest.json").write_text('{"neighbors": 5}')
    with pytest.raises(dtmr.InputError) as info:
        dtmr.Model.load(broken)
    assert info.value.file == str(broken / "manifest.json") and info.value.key
    # A model without calibration data (an older dtmr's) is refused, naming the file.
    (broken / "manifest.json").write_bytes((tiny_model_dir / "manifest.json").read_bytes())
    dtmr.Model.load(broken, tiny)
    (broken / "calibration.json").unlink()
    with pytest.raises(dtmr.InputError, match="calibration") as info:
        dtmr.Model.load(broken, tiny)
    assert info.value.file == str(broken / "calibration.json")
    # A calibration file that does not parse names its key.
    (broken / "calibration.json").write_text('{"format": "dtmr-calibration", "version": 1}')
    with pytest.raises(dtmr.InputError) as info:
        dtmr.Model.load(broken)
    assert info.value.file == str(broken / "calibration.json")
    # A model of another scenario.
    with pytest.raises(dtmr.InputError, match="controller"):
        dtmr.Model.load(tiny_model_dir, paper_sim)


def test_train_options_and_progress(tiny):
    calls = []
    small = dict(episodes=1, calibration_episodes=1)
    with pytest.raises(ValueError, match="bounds"):
        dtmr.train(tiny, bounds="median", **small)
    with pytest.raises(ValueError, match="frame"):
        dtmr.train(tiny, frame="diagonal", **small)
    with pytest.raises(ValueError, match="calibration_episodes"):
        dtmr.train(tiny, episodes=1, calibration_episodes=-1)
    with pytest.raises(ValueError, match="episodes"):
        dtmr.train(tiny, episodes=-1)

    def fail(done, total):
        calls.append((done, total))
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        dtmr.train(tiny, threads=2, progress=fail, bounds="max", **small)
    assert len(calls) == 1          # later calls are skipped after the exception
    calls.clear()
    m = dtmr.train(tiny, threads=2, bounds="conformal", alpha=0.5, frame="plan-chord",
                   progress=lambda d, t: calls.append((d, t)), **small)
    done, total = calls[-1]
    assert done == total >= 6 and m.bounds_estimator == "conformal"
    assert m.bounds_frame == "plan-chord" and m.bounds_alpha == 0.5
    # As `dtmr train`: calibration too small for a stated level is refused before any episode
    # (the joint-conformal tubes' default alpha 0.05 needs 19 episodes per label, the
    # scenario's plausible_alpha 0.5 one).
    # The error names the keyword at fault (alpha, calibration_episodes), not a CLI flag.
    with pytest.raises(ValueError, match=r"^alpha: joint-conformal deviation tubes at level 0.05 "
                       r"need at least 19 calibration episodes"):
        dtmr.train(tiny, **small)
    with pytest.raises(ValueError, match=r"^calibration_episodes: plausible sets "
                       r"\(recovery.plausible_alpha\)"):
        dtmr.train(dtmr.Scenario.parse(TINY.read_text().replace("plausible_alpha: 0.5",
                                                                "plausible_alpha: 0.05")),
                   bounds="max", **small)
    # Its reachable sets are in the plan-chord frame (the v2 tubes: both frames are decided).
    plan = np.column_stack([np.linspace(0.0, 2.0, tiny.horizon_steps + 1),
                            np.zeros(tiny.horizon_steps + 1)])
    bounded = [f for f in m.failures if np.all(np.isfinite(m.sigma("c0", f)))]
    for f in bounded:
        assert dtmr.reach.reachable_set_for(tiny, m, "c0", f, plan).frame == "plan-chord"


def test_train_releases_the_gil(tiny):
    ticks, seconds = ticks_during(lambda: dtmr.train(tiny, threads=1, seed=3, bounds="max",
                                                     episodes=8, calibration_episodes=8))
    # Were the GIL held, this thread could not wake at all during the call (a tick or two around).
    assert seconds > 0.1, "the call is too short to tell"
    assert ticks >= 5, f"{ticks} ticks during a {seconds:.2f} s call"
