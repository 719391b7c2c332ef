#!/usr/bin/python3
"""Export a fitted scikit-learn DecisionTreeClassifier to dtmr's tree.json.

A user who trains in Python can then certify and query the tree with dtmr (`dtmr tree predict`,
`dtmr tree margin`, the recovery loop). Run with Debian's /usr/bin/python3 (python3-sklearn).

Features: the classifier's columns are named with `feature_names`, each one of
  dx, dy, dtheta          a continuous feature,
  controller              the controller as an ordinal code (index into `controllers`),
  controller=NAME         a one-hot indicator of controller NAME.
Splits on the controller columns become dtmr subset splits (`left_controllers`).

Thresholds: scikit-learn casts X to float32 and tests float32(x) <= t. By default each threshold
t is replaced by the largest double t' such that, for every double x, x <= t' exactly when
float32(x) <= t (round to nearest, ties to even), so dtmr predicts exactly as scikit-learn on any
double input. `exact_float32=False` keeps scikit-learn's thresholds as they are.

Class counts: tree_.value holds weighted class counts; without sample or class weights they are
the training counts. With weights they are rounded to integers (dtmr's class_counts are counts).

Usage as a script (model pickled with pickle/joblib):
  /usr/bin/python3 scripts/sklearn_to_dtmr.py MODEL.pkl --features dx,dy,dtheta,controller \
      --controllers mpc_a,mpc_b [--samples TRAIN.csv] --out tree.json
"""
import argparse
import json
import math
import pickle
import sys

import numpy as np

FEATURES = ("dx", "dy", "dtheta")


def float32_exact_threshold(t):
    """Largest double t' with (x <= t') == (float32(x) <= t) for all doubles x."""
    f = np.float32(t)
    if float(f) > t:
        f = np.nextafter(f, np.float32(-np.inf), dtype=np.float32)
    up = np.nextafter(f, np.float32(np.inf), dtype=np.float32)
    if not np.isfinite(up):
        return float(t)
    mid = (float(f) + float(up)) / 2.0  # exact in double
    even = (int(np.array(f, dtype=np.float32).view(np.uint32)) & 1) == 0
    # Doubles below mid round to f or lower; mid itself rounds to f only if f is even.
    return mid if even else float(np.nextafter(mid, -np.inf))


def inverse_std_weights(x3):
    """1 / standard deviation per axis (1 where it is 0), as dtmr's fit computes them."""
    w = {}
    for a, name in enumerate(FEATURES):
        sd = float(np.std(np.asarray(x3)[:, a]))
        w[name] = 1.0 / sd if sd > 0 and math.isfinite(1.0 / sd) else 1.0
    return w


def export_tree(clf, feature_names, controllers, metric_weights=None, exact_float32=True):
    """Returns tree.json as a dict."""
    tree = clf.tree_
    if tree.n_outputs != 1:
        raise ValueError("only single-output classifiers are supported")
    if len(feature_names) != tree.n_features:
        raise ValueError(f"{len(feature_names)} feature names for {tree.n_features} features")
    controllers = list(controllers)
    code = {name: i for i, name in enumerate(controllers)}
    for f in feature_names:
        if f in FEATURES or f == "controller":
            continue
        if f.startswith("controller=") and f[len("controller="):] in code:
            continue
        raise ValueError(f"unknown feature name {f!r}")
    labels = [str(c) for c in clf.classes_]
    if len(set(labels)) != len(labels):
        raise ValueError("class names are not unique as strings")
    nodes = []
    for n in range(tree.node_count):
        counts = tree.value[n][0]
        node = {"id": n, "label": labels[int(np.argmax(counts))],
                "class_counts": [int(round(float(c))) for c in counts]}
        left, right = int(tree.children_left[n]), int(tree.children_right[n])
        if left < 0:
            node["leaf"] = True
        else:
            name = feature_names[int(tree.feature[n])]
            t = float(tree.threshold[n])
            if name in FEATURES:
                node["feature"] = name
                node["threshold"] = float32_exact_threshold(t) if exact_float32 else t
            elif name == "controller":
                node["feature"] = "controller"
                node["left_controllers"] = [c for c in controllers if np.float32(code[c]) <= t]
            else:  # one-hot: the indicator is 1 for NAME, 0 for every other controller
                hot = name[len("controller="):]
                node["feature"] = "controller"
                node["left_controllers"] = [
                    c for c in controllers if (1.0 if c == hot else 0.0) <= t]
            node["left"], node["right"] = left, right
        nodes.append(node)
    weights = metric_weights or {name: 1.0 for name in FEATURES}
    return {"format": "dtmr-tree", "version": 1,
            "features": ["dx", "dy", "dtheta", "controller"],
            "labels": labels, "controllers": controllers,
            "metric_weights": {k: float(weights[k]) for k in FEATURES},
            "training": {"source": "scikit-learn", "criterion": clf.criterion,
                         "max_depth": -1 if clf.max_depth is None else int(clf.max_depth),
                         "min_samples_leaf": clf.min_samples_leaf,
                         "min_samples_split": clf.min_samples_split,
                         "float32_exact_thresholds": bool(exact_float32)},
            "nodes": nodes}


def read_samples_xyz(path):
    rows = np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")
    return np.column_stack([rows["dx"], rows["dy"], rows["dtheta"]]).astype(float)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("model", help="pickled DecisionTreeClassifier")
    p.add_argument("--features", required=True, help="comma-separated column names")
    p.add_argument("--controllers", required=True, help="comma-separated controller names")
    p.add_argument("--samples", help="training CSV for the default metric weights (1/std)")
    p.add_argument("--raw-thresholds", action="store_true",
                   help="keep scikit-learn's thresholds (no float32-exact conversion)")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    with open(a.model, "rb") as f:
        clf = pickle.load(f)
    weights = inverse_std_weights(read_samples_xyz(a.samples)) if a.samples else None
    doc = export_tree(clf, a.features.split(","), a.controllers.split(","), weights,
                      exact_float32=not a.raw_thresholds)
    with open(a.out + ".tmp", "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    import os
    os.replace(a.out + ".tmp", a.out)
    print(f"wrote {a.out}: {len(doc['nodes'])} nodes")


if __name__ == "__main__":
    main(sys.argv[1:])
