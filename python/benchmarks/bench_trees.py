#!/usr/bin/python3
"""Times dtmr.trees from Python against scikit-learn on 10^5 rows (benchmarks/RESULTS.md).

One scikit-learn DecisionTreeClassifier (max_depth 12, min_samples_leaf 5, the controller as an
ordinal fourth column) is fit on 10^5 rows and imported with dtmr.trees.from_sklearn, so both
libraries predict with the same tree; then, on 10^5 fresh rows, the median over --repeats runs of
  sklearn   clf.predict(X4)                           (X4: float64 (n, 4))
  dtmr      tree.predict(X, controller=codes)         (X: float64 (n, 3), used in place)
  dtmr      tree.boundary_distance(X, controller=codes) (exact distance + witness per row)
  dtmr      tree.perturbation_set(X, controller=codes)  (the kNN scheme, on the 10^5 samples)
Usage: PYTHONPATH=build/python /usr/bin/python3 python/benchmarks/bench_trees.py [--repeats 15]
"""
import argparse
import statistics
import time

import numpy as np
from sklearn.tree import DecisionTreeClassifier

import dtmr
from dtmr.trees import from_sklearn

CONTROLLERS = ["c0", "c1", "c2", "c3"]


def data(n, rng):
    c = rng.integers(0, 4, n)
    y = rng.integers(0, 6, n)
    centres = rng.normal(0, 0.3, (6, 4, 3))
    x = centres[y, c] + rng.normal(0, 0.15, (n, 3))
    x[:, 2] = dtmr.trees.wrap_angle(x[:, 2])
    return x, c, y


def median_seconds(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--rows", type=int, default=100_000)
    p.add_argument("--repeats", type=int, default=15)
    a = p.parse_args()
    rng = np.random.default_rng(1)
    x, c, y = data(a.rows, rng)
    clf = DecisionTreeClassifier(max_depth=12, min_samples_leaf=5, random_state=0)
    clf.fit(np.column_stack([x, c]), y)
    tree = from_sklearn(clf, controllers=CONTROLLERS)
    q, qc, _ = data(a.rows, rng)
    q4 = np.column_stack([q, qc.astype(float)])
    codes = qc.astype(np.int32)
    assert (tree.predict(q, controller=codes) == clf.predict(q4)).all()
    tree.boundary_distance(q[:10], controller=codes[:10])        # builds the box partition
    train = (x, y, np.array(CONTROLLERS)[c])
    tree.perturbation_set(q[:10], controller=codes[:10], train=train)   # builds the kd-trees
    results = {
        "sklearn predict": median_seconds(lambda: clf.predict(q4), a.repeats),
        "dtmr predict": median_seconds(lambda: tree.predict(q, controller=codes), a.repeats),
        "dtmr boundary_distance": median_seconds(
            lambda: tree.boundary_distance(q, controller=codes), a.repeats),
        "dtmr perturbation_set": median_seconds(
            lambda: tree.perturbation_set(q, controller=codes, train=train), a.repeats),
    }
    print(f"tree: {clf.tree_.node_count} nodes, {tree.get_n_leaves()} leaves, depth "
          f"{tree.get_depth()}; {a.rows} query rows; median of {a.repeats}")
    base = results["sklearn predict"]
    for name, s in results.items():
        print(f"{name:24s} {s * 1e3:9.2f} ms  {s / a.rows * 1e9:8.1f} ns/row  "
              f"{s / base:6.2f} x sklearn predict")


if __name__ == "__main__":
    main()
