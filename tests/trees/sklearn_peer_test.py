#!/usr/bin/python3
"""Peer test of dtmr's trees against scikit-learn (run by ctest with Debian's /usr/bin/python3).

1. On several datasets, dtmr's CART (`dtmr tree fit`) and scikit-learn's DecisionTreeClassifier
   with the same parameters reach test accuracies within 0.5 percentage point.
2. A scikit-learn tree exported with scripts/sklearn_to_dtmr.py predicts in dtmr exactly as in
   scikit-learn on every test row (including rows placed on and next to every threshold).
Exit code 77 (ctest SKIP) if scikit-learn is not installed.
"""
import argparse
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
    from sklearn.datasets import make_classification
    from sklearn.tree import DecisionTreeClassifier
except ImportError as e:  # pragma: no cover
    print(f"SKIP: scikit-learn/numpy not available ({e}); install python3-sklearn")
    sys.exit(77)

CONTROLLERS = ["mpc_a", "mpc_b", "mpc_c"]
PI = np.pi


def wrap(a):
    a = np.remainder(a + PI, 2 * PI) - PI
    a[a <= -PI] += 2 * PI
    return a


def dataset(name, n, rng):
    c = rng.integers(0, 3, n)
    if name == "offsets":  # failure signatures whose size depends on the controller
        y = rng.integers(0, 4, n)
        off = np.array([[0, 0, 0], [0.3, 0.1, 0.2], [0.3, -0.1, -0.2], [-0.2, 0.4, 0.0]])
        scale = np.array([1.0, 1.5, 0.7])[c][:, None]
        x = off[y] * scale + rng.normal(0, 0.12, (n, 3))
    elif name == "rules":  # axis-aligned ground truth with 5% label noise, wrap-crossing dtheta
        x = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-PI, PI, n)])
        y = np.where(x[:, 0] > 0.2, 1, np.where(np.abs(x[:, 2]) > 2.5, 2, 0))
        y = np.where((c == 2) & (x[:, 1] < -0.4), 3, y)
        noise = rng.random(n) < 0.05
        y[noise] = rng.integers(0, 4, noise.sum())
    elif name == "classification":
        x, y = make_classification(n_samples=n, n_features=3, n_informative=3, n_redundant=0,
                                   n_classes=4, n_clusters_per_class=2, class_sep=1.2,
                                   random_state=int(rng.integers(1 << 30)))
        x = x * 0.3
        x[:, 2] = x[:, 2] + 0.5 * c
    elif name == "rings":  # labels by radius; controller shifts the rings
        r = rng.uniform(0, 1.5, n)
        t = rng.uniform(-PI, PI, n)
        x = np.column_stack([r * np.cos(t), r * np.sin(t), rng.normal(0, 1, n)])
        y = np.minimum((r * (1 + 0.3 * c) / 0.5).astype(int), 3)
    else:
        raise ValueError(name)
    x[:, 2] = wrap(x[:, 2])
    labels = np.array(["f%d" % v for v in y])
    return x, c, labels


def write_csv(path, x, c, labels):
    with open(path, "w") as f:
        f.write("dx,dy,dtheta,controller,failure\n")
        for i in range(len(x)):
            f.write("%r,%r,%r,%s,%s\n" % (float(x[i, 0]), float(x[i, 1]), float(x[i, 2]),
                                         CONTROLLERS[c[i]], labels[i]))


def dtmr_predict(dtmr, tree, csv, out):
    subprocess.run([dtmr, "tree", "predict", "--tree", tree, "--samples", csv, "--out", out],
                   check=True)
    with open(out) as f:
        next(f)
        return np.array([line.split(",", 1)[0] for line in f])


def onehot(x, c):
    return np.column_stack([x] + [(c == k).astype(float) for k in range(3)])


def threshold_rows(clf, names, x, c, rng):
    """Rows on, and one double / one float32 step beside, every continuous threshold."""
    rows, ctrl = [], []
    t = clf.tree_
    for n in range(t.node_count):
        if t.children_left[n] < 0 or names[t.feature[n]] not in ("dx", "dy", "dtheta"):
            continue
        a = ("dx", "dy", "dtheta").index(names[t.feature[n]])
        th = float(t.threshold[n])
        f32 = np.float32(th)
        for v in (th, np.nextafter(th, -np.inf), np.nextafter(th, np.inf), float(f32),
                  float(np.nextafter(f32, np.float32(-np.inf))),
                  float(np.nextafter(f32, np.float32(np.inf))),
                  (float(f32) + float(np.nextafter(f32, np.float32(np.inf)))) / 2):
            if a == 2 and not (-PI < v <= PI):
                continue
            i = int(rng.integers(len(x)))
            row = x[i].copy()
            row[a] = v
            rows.append(row)
            ctrl.append(c[i])
    return np.array(rows).reshape(-1, 3), np.array(ctrl, dtype=int)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dtmr", required=True)
    p.add_argument("--exporter", required=True)
    a = p.parse_args()
    sys.path.insert(0, os.path.dirname(a.exporter))
    import sklearn_to_dtmr

    rng = np.random.default_rng(20261213)
    params = [dict(criterion="gini", max_depth=6, min_samples_leaf=1),
              dict(criterion="entropy", max_depth=10, min_samples_leaf=5),
              dict(criterion="gini", max_depth=None, min_samples_leaf=20)]
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("offsets", "rules", "classification", "rings"):
            x, c, y = dataset(name, 60000, rng)
            tr, te = slice(0, 20000), slice(20000, None)
            train, test = os.path.join(tmp, "train.csv"), os.path.join(tmp, "test.csv")
            write_csv(train, x[tr], c[tr], y[tr])
            write_csv(test, x[te], c[te], y[te])
            for prm in params:
                args = [a.dtmr, "tree", "fit", "--samples", train, "--out",
                        os.path.join(tmp, "tree.json"), "--criterion", prm["criterion"],
                        "--min-samples-leaf", str(prm["min_samples_leaf"])]
                if prm["max_depth"] is not None:
                    args += ["--max-depth", str(prm["max_depth"])]
                subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
                ours = dtmr_predict(a.dtmr, os.path.join(tmp, "tree.json"), test,
                                    os.path.join(tmp, "pred.csv"))
                acc_dtmr = float(np.mean(ours == y[te]))
                clf = DecisionTreeClassifier(random_state=0, **prm)
                clf.fit(onehot(x[tr], c[tr]), y[tr])
                acc_sk = float(np.mean(clf.predict(onehot(x[te], c[te])) == y[te]))
                diff = 100 * (acc_dtmr - acc_sk)
                status = "ok" if abs(diff) <= 0.5 else "FAIL"
                print(f"{name:15s} {prm}: dtmr {100 * acc_dtmr:.2f}%  sklearn {100 * acc_sk:.2f}%"
                      f"  diff {diff:+.2f} pp  {status}")
                if status != "ok":
                    failures.append((name, prm, diff))

                # Export scikit-learn's tree (one-hot and ordinal controller) and compare exactly.
                for encoding in ("onehot", "ordinal"):
                    if encoding == "onehot":
                        names = ["dx", "dy", "dtheta"] + ["controller=" + k for k in CONTROLLERS]
                        enc = onehot
                        model = clf
                    else:
                        names = ["dx", "dy", "dtheta", "controller"]
                        enc = lambda xx, cc: np.column_stack([xx, cc.astype(float)])
                        model = DecisionTreeClassifier(random_state=0, **prm)
                        model.fit(enc(x[tr], c[tr]), y[tr])
                    doc = sklearn_to_dtmr.export_tree(
                        model, names, CONTROLLERS,
                        sklearn_to_dtmr.inverse_std_weights(x[tr]))
                    exported = os.path.join(tmp, "exported.json")
                    import json
                    with open(exported, "w") as f:
                        json.dump(doc, f)
                    xt, ct = threshold_rows(model, names, x[te], c[te], rng)
                    xq = np.vstack([x[te], xt])
                    cq = np.concatenate([c[te], ct])
                    write_csv(os.path.join(tmp, "q.csv"), xq, cq, np.array(["?"] * len(xq)))
                    got = dtmr_predict(a.dtmr, exported, os.path.join(tmp, "q.csv"),
                                       os.path.join(tmp, "pred2.csv"))
                    want = model.predict(enc(xq, cq))
                    mismatches = int(np.sum(got != want))
                    print(f"  exported ({encoding}, {model.tree_.node_count} nodes): "
                          f"{len(xq)} rows ({len(xt)} at thresholds), {mismatches} mismatches")
                    if mismatches:
                        failures.append((name, prm, encoding, mismatches))
    if failures:
        print("FAILED:", failures)
        return 1
    print("all peer checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
