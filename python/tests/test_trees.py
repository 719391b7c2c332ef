"""dtmr.trees.DecisionTree: the scikit-learn-shaped API, boundary distances and the kNN scheme
against brute-force numpy computations written here independently of the C++ code."""
import numpy as np
import pytest

import dtmr
from dtmr.trees import DecisionTree
from conftest import run_cli, ticks_during_long
from reference import brute_label_distances, brute_support_distances, point_distance

PI = np.pi
CONTROLLERS = np.array(["ca", "cb", "cc"])


def dataset(n, seed):
    rng = np.random.default_rng(seed)
    c = rng.integers(0, 3, n)
    y = rng.integers(0, 4, n)
    offsets = np.array([[0, 0, 0], [0.3, 0.1, 0.2], [0.3, -0.1, -0.2], [-0.2, 0.4, 3.0]])
    x = offsets[y] * np.array([1.0, 1.5, 0.7])[c][:, None] + rng.normal(0, 0.12, (n, 3))
    x[:, 2] = dtmr.trees.wrap_angle(x[:, 2])   # the last class straddles dtheta = +-pi
    labels = np.array(["nominal", "f1", "f2", "f3"])[y]
    return x, labels, CONTROLLERS[c]


@pytest.fixture(scope="module")
def fitted():
    x, y, c = dataset(3000, 1)
    return DecisionTree(max_depth=8, min_samples_leaf=3).fit(x, y, controller=c), (x, y, c)


@pytest.fixture(scope="module")
def queries():
    x, _, c = dataset(400, 2)
    return x, c


# -- the scikit-learn-shaped API --------------------------------------------------------------
def test_fit_predict_proba_apply(fitted, queries):
    tree, (x, y, c) = fitted
    assert list(tree.classes_) == ["f1", "f2", "f3", "nominal"]
    assert tree.controllers_ == ["ca", "cb", "cc"] and tree.n_features_in_ == 3
    assert 2 <= tree.get_depth() <= 8 and tree.get_n_leaves() > 8
    assert tree.score(x, y, controller=c) > 0.8   # training accuracy
    assert tree.get_params()["max_depth"] == 8
    assert DecisionTree().set_params(max_depth=3).max_depth == 3
    qx, qc = queries
    p = tree.predict(qx, controller=qc)
    proba = tree.predict_proba(qx, controller=qc)
    assert proba.shape == (len(qx), 4)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0)
    np.testing.assert_array_equal(tree.classes_[proba.argmax(axis=1)], p)
    leaves = tree.apply(qx, controller=qc)
    assert (tree.tree_.nodes["feature"][leaves] == -1).all()
    # One name for all rows, or codes.
    np.testing.assert_array_equal(tree.predict(qx, controller="cb"),
                                  tree.predict(qx, controller=np.ones(len(qx), dtype=int)))


def test_matches_cli_tree_fit_and_predict(fitted, tmp_path):
    """The same samples through `dtmr tree fit|predict`: the same tree, the same predictions."""
    tree, (x, y, c) = fitted
    path = tmp_path / "train.csv"
    with open(path, "w") as f:
        f.write("dx,dy,dtheta,controller,failure\n")
        for i in range(len(x)):
            f.write(f"{x[i, 0]!r},{x[i, 1]!r},{x[i, 2]!r},{c[i]},{y[i]}\n")
    run_cli("tree", "fit", "--samples", path, "--out", tmp_path / "tree.json", "--max-depth", 8,
            "--min-samples-leaf", 3)
    cli_tree = DecisionTree.load(tmp_path / "tree.json")
    assert cli_tree.to_json()["nodes"] == tree.to_json()["nodes"]
    tree.save(tmp_path / "mine.json")
    run_cli("tree", "predict", "--tree", tmp_path / "mine.json", "--samples", path, "--out",
            tmp_path / "pred.csv")
    with open(tmp_path / "pred.csv") as f:
        next(f)
        cli = np.array([line.split(",", 1)[0] for line in f])
    np.testing.assert_array_equal(cli, tree.predict(x, controller=c))


def test_explain(fitted, queries):
    tree, _ = fitted
    qx, qc = queries
    for i in range(50):
        e = tree.explain(qx[i], controller=qc[i])
        assert e["label"] == tree.predict(qx[i:i + 1], controller=qc[i])[0]
        assert (e["lower"] < qx[i]).all() and (qx[i] <= e["upper"]).all()
        assert e["controllers"] is None or qc[i] in e["controllers"]
        assert isinstance(e["text"], str) and e["text"]


def test_save_load_round_trip(fitted, queries, tmp_path):
    tree, _ = fitted
    tree.save(tmp_path / "tree.json")
    again = DecisionTree.load(tmp_path / "tree.json")
    qx, qc = queries
    np.testing.assert_array_equal(again.predict(qx, controller=qc), tree.predict(qx, controller=qc))
    assert DecisionTree.from_json(tree.to_json()).get_n_leaves() == tree.get_n_leaves()


@pytest.mark.parametrize("share", [0.05, 0.3])
def test_support_region_distances_equal_brute_force(fitted, queries, share):
    tree, _ = fitted
    qx, qc = queries
    support = tree.label_distances(qx, controller=qc, support_share=share)
    decision = tree.label_distances(qx, controller=qc)
    for i in range(len(qx)):
        ref = brute_support_distances(tree, qx[i], qc[i], tree.metric_weights_, "l2", share)
        np.testing.assert_allclose(support[i], ref, rtol=1e-14)
    assert (support <= decision).all()        # a support region holds the decision region
    assert (support < decision).any()         # and more, on this noisy data
    with pytest.raises(ValueError, match="support_share"):
        tree.label_distances(qx[:2], controller=qc[:2], support_share=0.0)


def test_integer_labels_and_single_controller():
    x, y, _ = dataset(500, 3)
    yi = np.searchsorted(np.unique(y), y) * 10
    tree = DecisionTree(max_depth=4).fit(x, yi)
    assert tree.controllers_ == ["default"] and tree.classes_.dtype.kind == "i"
    assert set(tree.predict(x)) <= {0, 10, 20, 30}
    balanced = DecisionTree(max_depth=3, class_weight="balanced").fit(x, yi)
    assert balanced.get_n_leaves() >= 2


# -- boundary distance against brute force ----------------------------------------------------
@pytest.mark.parametrize("norm, weights", [("l2", None), ("linf", None), ("l2", [1.0, 2.0, 0.5])])
def test_boundary_distance_equals_brute_force(fitted, queries, norm, weights):
    tree, _ = fitted
    qx, qc = queries
    w = tree.metric_weights_ if weights is None else np.array(weights)
    r = tree.boundary_distance(qx, controller=qc, norm=norm, weights=weights, radius=0.5)
    pred_codes = np.searchsorted(tree.classes_, tree.predict(qx, controller=qc))
    all_labels = tree.label_distances(qx, controller=qc, norm=norm, weights=weights)
    for i in range(len(qx)):
        ref = brute_label_distances(tree, qx[i], qc[i], w, norm)
        assert ref[pred_codes[i]] == 0.0
        np.testing.assert_allclose(all_labels[i], ref, rtol=1e-14)
        other = np.where(np.arange(len(ref)) == pred_codes[i], np.inf, ref)
        np.testing.assert_allclose(r.distance[i], other.min(), rtol=1e-14)
        assert r.nearest_label[i] == tree.classes_[np.argmin(other)]
        # The witness lies in the other label's region, at the stated distance.
        assert r.witness_verified[i]
        assert tree.predict(r.witness[i:i + 1], controller=qc[i])[0] == r.nearest_label[i]
        np.testing.assert_allclose(point_distance(qx[i], r.witness[i], w, norm), r.distance[i],
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(r.within[i], (ref <= 0.5) | (np.arange(4) == pred_codes[i]))


def test_boundary_distance_for_given_labels(fitted, queries):
    tree, _ = fitted
    qx, qc = queries
    y = tree.predict(qx, controller=qc)
    truth = np.where(np.arange(len(y)) % 3 == 0, "f1", y)        # some rows "misclassified"
    r = tree.boundary_distance(qx, label=truth, controller=qc)
    base = tree.boundary_distance(qx, controller=qc)
    same = truth == y
    np.testing.assert_array_equal(r.distance[same], base.distance[same])
    assert (r.distance[~same] == 0).all()
    np.testing.assert_array_equal(r.witness[~same], qx[~same])
    with pytest.raises(ValueError, match="not a class"):
        tree.boundary_distance(qx, label="gale", controller=qc)


# -- the kNN perturbation scheme against brute force ------------------------------------------
def test_perturbation_set_equals_brute_force(fitted, queries):
    tree, (x, y, c) = fitted
    qx, qc = queries
    k = 7
    w = tree.metric_weights_
    r = tree.perturbation_set(qx, controller=qc, neighbors=k)
    for i in range(0, len(qx), 4):
        same = np.flatnonzero(c == qc[i])
        d = point_distance(x[same], qx[i], w, "l2")
        j = same[np.argmin(d)]
        assert r.nearest_sample[i] == j
        dj = np.sort(point_distance(x[same], x[j], w, "l2"))
        delta = dj[min(k, len(same)) - 1]
        np.testing.assert_allclose(r.delta[i], delta, rtol=1e-12)
        radius = max(delta, d.min())
        np.testing.assert_allclose(r.radius[i], radius, rtol=1e-12)
        inside = same[d <= radius * (1 + 1e-12)]
        np.testing.assert_array_equal(r.plausible[i], np.isin(tree.classes_, y[inside]))
        assert r.samples_within[i] == len(inside)


def test_perturbation_set_with_explicit_training_set(fitted, queries):
    tree, (x, y, c) = fitted
    qx, qc = queries
    a = tree.perturbation_set(qx, controller=qc)
    b = tree.perturbation_set(qx, controller=qc, train=(x, y, c))
    np.testing.assert_array_equal(a.plausible, b.plausible)
    np.testing.assert_array_equal(a.delta, b.delta)


# -- bad input --------------------------------------------------------------------------------
def test_bad_arrays(fitted):
    tree, _ = fitted
    good = np.zeros((5, 3))
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        tree.predict(np.zeros((5, 4)), controller="ca")
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        tree.predict(np.zeros(3), controller="ca")
    with pytest.raises(TypeError, match="real numbers"):
        tree.predict(np.array([["a", "b", "c"]]), controller="ca")
    with pytest.raises(TypeError, match="real numbers"):
        tree.predict(np.zeros((2, 3), dtype=complex), controller="ca")
    bad = good.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite value at row 3, column 1"):
        tree.predict(bad, controller="ca")
    far = good.copy()
    far[2, 2] = 4.0
    with pytest.raises(ValueError, match=r"dtheta.*\(-pi, pi\].*row 2"):
        tree.boundary_distance(far, controller="ca")
    with pytest.raises(ValueError, match="unknown controller"):
        tree.predict(good, controller="cz")
    with pytest.raises(ValueError, match="pass controller="):
        tree.predict(good)
    with pytest.raises(ValueError, match="code 7"):
        tree.predict(good, controller=np.full(5, 7))
    with pytest.raises(ValueError, match="one per row"):
        tree.predict(good, controller=np.array(["ca", "cb"]))
    with pytest.raises(ValueError, match="norm"):
        tree.boundary_distance(good, controller="ca", norm="l1")
    with pytest.raises(ValueError, match="weight"):
        tree.boundary_distance(good, controller="ca", weights=[1, -1, 1])
    with pytest.raises(ValueError, match="not fitted"):
        DecisionTree().predict(good)
    with pytest.raises(ValueError, match="min_samples_leaf"):
        DecisionTree(min_samples_leaf=0).fit(good, ["a"] * 5)


def test_float32_and_fortran_input_are_converted(fitted, queries):
    tree, _ = fitted
    qx, qc = queries
    x32 = qx.astype(np.float32)
    np.testing.assert_array_equal(tree.predict(x32, controller=qc),
                                  tree.predict(x32.astype(np.float64), controller=qc))
    np.testing.assert_array_equal(tree.predict(np.asfortranarray(qx), controller=qc),
                                  tree.predict(qx, controller=qc))


def test_bad_tree_json_is_an_input_error(tmp_path):
    path = tmp_path / "tree.json"
    path.write_text('{"format": "dtmr-tree", "version": 1, "nodes": []}')
    with pytest.raises(dtmr.InputError) as info:
        DecisionTree.load(path)
    assert info.value.file == str(path)


def test_float64_c_order_input_is_not_copied(fitted):
    # numpy's allocations are traced by tracemalloc; the C++ outputs are not. Predicting on
    # float64 C-order rows allocates no numpy memory of the size of X; float32 rows are copied.
    import tracemalloc
    tree, _ = fitted
    x = np.zeros((1_000_000, 3))
    codes = np.zeros(1, dtype=np.int32)
    core = tree.tree_
    tracemalloc.start()
    try:
        core.predict(x, codes)
        in_place = tracemalloc.get_traced_memory()[1]
        x32 = x.astype(np.float32)
        tracemalloc.reset_peak()
        base = tracemalloc.get_traced_memory()[0]
        core.predict(x32, codes)
        converted = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    assert in_place < 1_000_000, in_place
    assert converted >= x.nbytes, converted


def test_batch_queries_release_the_gil(fitted):
    tree, _ = fitted
    x, _, c = dataset(200_000, 3)
    tree.label_distances(x[:10], controller=c[:10])    # builds the box partition

    def batch(scale):  # more rows on a fast machine
        xs, cs = np.tile(x, (scale, 1)), np.tile(c, scale)
        return lambda: tree.label_distances(xs, controller=cs)

    ticks, seconds = ticks_during_long(batch, 0.1)
    # Were the GIL held, this thread could not wake at all during the call (a tick or two around).
    assert seconds > 0.1, "the call is too short to tell"
    assert ticks >= 5, f"{ticks} ticks during a {seconds:.2f} s call"
