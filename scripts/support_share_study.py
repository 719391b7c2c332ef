#!/usr/bin/python3
"""Coverage and mean set size of the boundary scheme's plausible sets for several support shares,
on a model's own calibration windows (never an audit's episodes).

    scripts/support_share_study.py MODEL_DIR [--shares 0.02 0.05 0.1] [--alpha 0.05]

The model's calibration.csv windows are split in two halves at random (seed 0): per (controller,
failure) the threshold is the ceil((n + 1)(1 - alpha))-th smallest score of the true failure on
the first half, and coverage / mean set size are measured on the second. A failure's region is
the leaves labelled with it (the decision regions, "decision") or, for a share s, also the leaves
where it is at least s of the training samples (tree.json class_counts; trees::LabelRegions). The
distance is the tree's metric (metric_weights, circular dtheta), written here in numpy from
docs/trees.md, independently of the C++ code. Uses every calibration window (the training
pipeline draws one per episode and cell), so the figures are a design study, not the guarantee.
Needs Debian's python3 with numpy.
"""
import argparse
import csv
import json
import math
import pathlib
import sys

import numpy as np

AXES = ["dx", "dy", "dtheta"]


def leaf_boxes(tree):
    """Per controller: (lo, hi, class_counts, label) of every non-empty leaf box lo < x <= hi."""
    nodes = {n["id"]: n for n in tree["nodes"]}
    out = {c: [] for c in tree["controllers"]}
    stack = [(0, np.array([-np.inf, -np.inf, -math.pi]), np.array([np.inf, np.inf, math.pi]),
              list(tree["controllers"]))]
    while stack:
        i, lo, hi, controllers = stack.pop()
        n = nodes[i]
        feature = n.get("feature")
        if feature is None:
            if (lo < hi).all():
                for c in controllers:
                    out[c].append((lo, hi, np.array(n["class_counts"], float), n["label"]))
        elif feature == "controller":
            left = [c for c in controllers if c in n["left_controllers"]]
            right = [c for c in controllers if c not in n["left_controllers"]]
            if left:
                stack.append((n["left"], lo, hi, left))
            if right:
                stack.append((n["right"], lo, hi, right))
        else:
            a, t = AXES.index(feature), n["threshold"]
            hl, lr = hi.copy(), lo.copy()
            hl[a], lr[a] = min(hi[a], t), max(lo[a], t)
            stack += [(n["left"], lo, hl, controllers), (n["right"], lr, hi, controllers)]
    return out


def box_distances(x, lo, hi, w):
    """(n, m) weighted L2 distances from the rows of x to the m boxes (circular on dtheta)."""
    total = np.zeros((len(x), len(lo)))
    for a in range(3):
        below = np.maximum(lo[None, :, a] - x[:, None, a], 0)
        above = np.maximum(x[:, None, a] - hi[None, :, a], 0)
        gap = below + above
        if a == 2:  # the nearer way round the circle, as AxisGap
            inside = (x[:, None, a] > lo[None, :, a]) & (x[:, None, a] <= hi[None, :, a])
            to_lo = np.abs(x[:, None, a] - lo[None, :, a])
            to_hi = np.abs(x[:, None, a] - hi[None, :, a])
            wrap = lambda d: np.minimum(d, 2 * math.pi - d)  # noqa: E731
            gap = np.where(inside, 0.0, np.minimum(wrap(to_lo), wrap(to_hi)))
        total += (w[a] * gap) ** 2
    return np.sqrt(total)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("model")
    p.add_argument("--shares", type=float, nargs="+", default=[0.02, 0.05, 0.1])
    p.add_argument("--alpha", type=float, default=0.05)
    args = p.parse_args()
    model = pathlib.Path(args.model)
    try:
        tree = json.loads((model / "tree.json").read_text())
        rows = list(csv.reader(open(model / "calibration.csv")))[1:]
    except (OSError, ValueError) as e:
        sys.exit(f"{model}: {e}")
    labels, w = tree["labels"], np.array([tree["metric_weights"][a] for a in AXES])
    code = {l: i for i, l in enumerate(labels)}
    x = np.array([[float(r[0]), float(r[1]), float(r[2])] for r in rows])
    controller = np.array([r[3] for r in rows])
    truth = np.array([code[r[4]] for r in rows])
    half = np.random.default_rng(0).integers(0, 2, len(rows))
    boxes = leaf_boxes(tree)
    print("| regions | coverage | mean set size | " + " | ".join(labels) + " |")
    print("| --- | --- | --- | " + " | ".join("---" for _ in labels) + " |")
    for share in [None] + args.shares:
        score = np.full((len(rows), len(labels)), np.inf)
        for c, lv in boxes.items():
            idx = np.where(controller == c)[0]
            if not len(idx) or not lv:
                continue
            lo, hi = np.array([b[0] for b in lv]), np.array([b[1] for b in lv])
            counts = np.array([b[2] for b in lv])
            region = np.zeros(counts.shape, bool)
            region[np.arange(len(lv)), [code[b[3]] for b in lv]] = True
            if share is not None:
                region |= (counts > 0) & (counts >= share * counts.sum(axis=1, keepdims=True))
            for s in range(0, len(idx), 20000):
                d = box_distances(x[idx[s:s + 20000]], lo, hi, w)
                for y in range(len(labels)):
                    if region[:, y].any():
                        score[idx[s:s + 20000], y] = d[:, region[:, y]].min(axis=1)
        threshold = {}
        for c in boxes:
            for y in range(len(labels)):
                s = np.sort(score[(controller == c) & (truth == y) & (half == 0), y])
                k = math.ceil((len(s) + 1) * (1 - args.alpha)) - 1
                threshold[c, y] = s[k] if k < len(s) else np.inf
        test = np.where(half == 1)[0]
        q = np.array([[threshold[c, y] for y in range(len(labels))] for c in controller[test]])
        member = score[test] <= q
        covered = member[np.arange(len(test)), truth[test]]
        size = member.sum(axis=1)
        per = [f"{covered[truth[test] == y].mean():.3f} / {size[truth[test] == y].mean():.2f}"
               for y in range(len(labels))]
        name = "decision" if share is None else f"support {share:g}"
        print(f"| {name} | {covered.mean():.4f} | {size.mean():.3f} | " + " | ".join(per) + " |",
              flush=True)


if __name__ == "__main__":
    main()
