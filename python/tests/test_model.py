"""dtmr.train and dtmr.Model: the same model as `dtmr train` for the same arguments; save/load;
bad model directories; the GIL released while training."""
import json

import numpy as np
import pytest

import dtmr
from conftest import TINY, TRAIN_ARGS, run_cli, ticks_during


@pytest.fixture(scope="module")
def cli_model_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_model")
    run_cli("train", "--scenario", TINY, "--out", out, "--episodes", TRAIN_ARGS["episodes"],
            "--seed", TRAIN_ARGS["seed"], "--threads", 2)
    return out


def test_python_training_writes_what_the_cli_writes(tiny_model_dir, cli_model_dir):
    for f in ("samples.csv", "tree.json", "bounds.json"):
        assert (tiny_model_dir / f).read_text() == (cli_model_dir / f).read_text(), f
    ours = json.loads((tiny_model_dir / "manifest.json").read_text())
    theirs = json.loads((cli_model_dir / "manifest.json").read_text())
    for d in (ours, theirs):
        d.pop("training_seconds")
    assert ours == theirs


def test_model_contents(tiny_model, tiny):
    m = tiny_model
    assert m.controllers == ["c0", "cw", "cs"]
    assert m.failures == ["nominal", "wind", "steer"]
    assert m.horizon_steps == tiny.horizon_steps and m.deviation_steps == 5
    samples = m.samples
    assert len(samples) == len(m.deltas) > 100 and samples.X.shape == (len(samples), 3)
    assert m.median_delta == np.sort(m.deltas)[len(m.deltas) // 2]
    sx, sy = m.sigma("cw", "wind")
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


def test_in_memory_model_equals_reloaded(tiny, tiny_model_dir, tmp_path):
    trained = dtmr.train(tiny, threads=1, **TRAIN_ARGS)   # threads do not change the model
    trained.save(tmp_path)
    for f in ("samples.csv", "tree.json", "bounds.json"):
        assert (tmp_path / f).read_text() == (tiny_model_dir / f).read_text(), f
    loaded = dtmr.Model.load(tmp_path)
    np.testing.assert_array_equal(trained.deltas, loaded.deltas)
    assert trained.median_delta == loaded.median_delta
    # A loaded model saves the files it was loaded from.
    loaded.save(tmp_path / "copy")
    for f in ("samples.csv", "tree.json", "bounds.json", "manifest.json"):
        assert (tmp_path / "copy" / f).read_bytes() == (tmp_path / f).read_bytes()


def test_bad_model_directories(tiny, tiny_model_dir, tmp_path, paper_sim):
    with pytest.raises(dtmr.InputError, match="model directory not found"):
        dtmr.Model.load(tmp_path / "absent")
    broken = tmp_path / "broken"
    broken.mkdir()
    for f in ("samples.csv", "tree.json", "bounds.json"):
        (broken / f).write_bytes((tiny_model_dir / f).read_bytes())
    (broken / "manifest.json").write_text('{"neighbors": 5}')
    with pytest.raises(dtmr.InputError) as info:
        dtmr.Model.load(broken)
    assert info.value.file == str(broken / "manifest.json") and info.value.key
    # A model of another scenario.
    with pytest.raises(dtmr.InputError, match="controller"):
        dtmr.Model.load(tiny_model_dir, paper_sim)


def test_train_options_and_progress(tiny):
    calls = []
    with pytest.raises(ValueError, match="bounds"):
        dtmr.train(tiny, episodes=1, bounds="median")
    with pytest.raises(ValueError, match="episodes"):
        dtmr.train(tiny, episodes=-1)

    def fail(done, total):
        calls.append((done, total))
        raise RuntimeError("stop")

    with pytest.raises(RuntimeError, match="stop"):
        dtmr.train(tiny, episodes=1, threads=2, progress=fail)
    assert len(calls) == 1          # later calls are skipped after the exception
    calls.clear()
    m = dtmr.train(tiny, episodes=1, threads=2, bounds="conformal", alpha=0.5,
                   progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (9, 9) and m.bounds_estimator == "conformal"


def test_train_releases_the_gil(tiny):
    ticks, seconds = ticks_during(lambda: dtmr.train(tiny, episodes=2, threads=1, seed=3))
    assert seconds > 0.3, "the call is too short to tell"
    assert ticks >= 10, f"{ticks} ticks during a {seconds:.2f} s call"
