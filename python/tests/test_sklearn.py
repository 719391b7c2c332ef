"""dtmr.trees.from_sklearn: a fitted DecisionTreeClassifier predicts in dtmr exactly what it
predicts in scikit-learn (float32 threshold conventions, PITFALLS.md), on 10 000 points and on
points placed on and beside every threshold; boundary distances of the imported tree against
brute force."""
import numpy as np
import pytest

sklearn_tree = pytest.importorskip("sklearn.tree")

import dtmr
from dtmr.trees import from_sklearn
from reference import brute_label_distances

PI = np.pi
CONTROLLERS = ["mpc_a", "mpc_b", "mpc_c"]


def data(n, seed):
    rng = np.random.default_rng(seed)
    c = rng.integers(0, 3, n)
    x = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-PI, PI, n)])
    y = np.where(x[:, 0] > 0.2, 1, np.where(np.abs(x[:, 2]) > 2.5, 2, 0))
    y = np.where((c == 2) & (x[:, 1] < -0.4), 3, y)
    noise = rng.random(n) < 0.05
    y[noise] = rng.integers(0, 4, noise.sum())
    return x, c, np.array(["f%d" % v for v in y])


def threshold_points(clf, axes, x, c, rng):
    """Rows on, one double beside, and one float32 step beside every continuous threshold."""
    rows, ctrl = [], []
    t = clf.tree_
    for n in range(t.node_count):
        f = t.feature[n]
        if t.children_left[n] < 0 or f >= len(axes):
            continue
        th = float(t.threshold[n])
        f32 = np.float32(th)
        for v in (th, np.nextafter(th, -np.inf), np.nextafter(th, np.inf), float(f32),
                  float(np.nextafter(f32, np.float32(-np.inf))),
                  float(np.nextafter(f32, np.float32(np.inf)))):
            if axes[f] == 2 and not -PI < v <= PI:
                continue
            i = int(rng.integers(len(x)))
            row = x[i].copy()
            row[axes[f]] = v
            rows.append(row)
            ctrl.append(c[i])
    return np.array(rows).reshape(-1, 3), np.array(ctrl, dtype=int)


ENCODINGS = {
    "no controller": (lambda x, c: x, None),
    "ordinal": (lambda x, c: np.column_stack([x, c.astype(float)]), CONTROLLERS),
    "one-hot": (lambda x, c: np.column_stack([x] + [(c == k).astype(float) for k in range(3)]),
                None),
}


@pytest.mark.parametrize("encoding", list(ENCODINGS))
@pytest.mark.parametrize("params", [dict(max_depth=None, min_samples_leaf=1),
                                    dict(max_depth=8, min_samples_leaf=5, criterion="entropy")])
def test_predicts_exactly_what_sklearn_predicts(encoding, params):
    encode, controllers = ENCODINGS[encoding]
    x, c, y = data(20000, 1)
    clf = sklearn_tree.DecisionTreeClassifier(random_state=0, **params)
    clf.fit(encode(x[:10000], c[:10000]), y[:10000])
    names = None
    if encoding == "one-hot":
        names = ["dx", "dy", "dtheta"] + ["controller=" + k for k in CONTROLLERS]
    tree = from_sklearn(clf, controllers=controllers, feature_names=names)
    np.testing.assert_array_equal(tree.classes_, clf.classes_)
    rng = np.random.default_rng(2)
    xt, ct = threshold_points(clf, [0, 1, 2], x[10000:], c[10000:], rng)
    xq = np.vstack([x[10000:], xt])      # 10 000 fresh points + the threshold points
    cq = np.concatenate([c[10000:], ct])
    assert len(xq) >= 10000 + len(xt) and len(xt) > 100
    ctrl = None if encoding == "no controller" else np.array(CONTROLLERS)[cq]
    got = tree.predict(xq, controller=ctrl)
    want = clf.predict(encode(xq, cq))
    assert int(np.sum(got != want)) == 0
    # predict_proba agrees on unweighted trees (leaf class frequencies).
    np.testing.assert_allclose(tree.predict_proba(xq[:500], controller=None if ctrl is None
                                                  else ctrl[:500]),
                               clf.predict_proba(encode(xq[:500], cq[:500])), atol=1e-12)


def test_raw_thresholds_can_disagree_but_exact_ones_never_do():
    x, c, y = data(5000, 3)
    clf = sklearn_tree.DecisionTreeClassifier(random_state=0).fit(x, y)
    xt, _ = threshold_points(clf, [0, 1, 2], x, c, np.random.default_rng(4))
    exact = from_sklearn(clf)
    np.testing.assert_array_equal(exact.predict(xt), clf.predict(xt))
    raw = from_sklearn(clf, exact_float32=False)
    assert np.sum(raw.predict(xt) != clf.predict(xt)) > 0


def test_boundary_distance_of_an_imported_tree_equals_brute_force():
    x, c, y = data(4000, 5)
    clf = sklearn_tree.DecisionTreeClassifier(max_depth=7, random_state=0)
    clf.fit(np.column_stack([x, c.astype(float)]), y)
    tree = from_sklearn(clf, controllers=CONTROLLERS, metric_weights={"dx": 1, "dy": 2, "dtheta": 0.5})
    np.testing.assert_array_equal(tree.metric_weights_, [1, 2, 0.5])
    q, qc, _ = data(200, 6)
    names = np.array(CONTROLLERS)[qc]
    r = tree.boundary_distance(q, controller=names)
    pred = np.searchsorted(tree.classes_, tree.predict(q, controller=names))
    for i in range(len(q)):
        ref = brute_label_distances(tree, q[i], names[i], tree.metric_weights_, "l2")
        ref[pred[i]] = np.inf
        np.testing.assert_allclose(r.distance[i], ref.min(), rtol=1e-14)
        assert r.witness_verified[i]


def test_needs_controller_names_for_an_ordinal_column():
    x, c, y = data(500, 7)
    clf = sklearn_tree.DecisionTreeClassifier(max_depth=3).fit(np.column_stack([x, c]), y)
    with pytest.raises(ValueError, match="controllers="):
        from_sklearn(clf)
    clf5 = sklearn_tree.DecisionTreeClassifier(max_depth=3).fit(np.column_stack([x, c, c]), y)
    with pytest.raises(ValueError, match="feature_names="):
        from_sklearn(clf5)
