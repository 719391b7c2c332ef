#!/usr/bin/python3
"""Times dtmr.trees from Python against scikit-learn on 10^5 rows (benchmarks/RESULTS.md).

One scikit-learn DecisionTreeClassifier (max_depth 12, min_samples_leaf 5, the controller as an
ordinal fourth column) is fit on 10^5 rows and imported with dtmr.trees.from_sklearn, so both
libraries predict with the same tree; then, on 10^5 fresh rows, the medians (wall and process CPU time) over --repeats runs of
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
    """Medians of the wall time and of the process CPU time (one thread) over `repeats` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        f()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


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
    base_wall, base_cpu = results["sklearn predict"]
    print(f"{'':24s} {'wall [ms]':>10s} {'CPU [ms]':>10s} {'CPU ns/row':>11s} "
          f"{'wall ratio':>11s} {'CPU ratio':>10s}  (ratios to sklearn predict)")
    for name, (wall, cpu) in results.items():
        print(f"{name:24s} {wall * 1e3:10.2f} {cpu * 1e3:10.2f} {cpu / a.rows * 1e9:11.1f} "
              f"{wall / base_wall:11.2f} {cpu / base_cpu:10.2f}")


if __name__ == "__main__":
    main()
