"""Brute-force numpy references for the tree tests, written from docs/trees.md and independent of
the C++ code: the leaf boxes of a tree walked from its node arrays, the weighted L2 / L-infinity
distance with a circular dtheta, and the distance to every label's region."""
import numpy as np

PI = np.pi


def leaf_boxes(tree, controller, with_leaf=False):
    """(lo, hi, label code) of every non-empty leaf box lo < x <= hi reached by `controller`
    (with the leaf's node id last if with_leaf)."""
    nodes = tree.tree_.nodes
    code = tree.controllers_.index(controller)
    boxes, stack = [], [(0, np.array([-np.inf, -np.inf, -PI]), np.array([np.inf, np.inf, PI]))]
    while stack:
        n, lo, hi = stack.pop()
        f = nodes["feature"][n]
        if f < 0:
            if (lo < hi).all():
                boxes.append((lo, hi, nodes["label"][n]) + ((n,) if with_leaf else ()))
            continue
        if f == 3:
            left = (int(nodes["left_controllers"][n]) >> code) & 1
            stack.append((nodes["left"][n] if left else nodes["right"][n], lo, hi))
            continue
        t = nodes["threshold"][n]
        hl, lr = hi.copy(), lo.copy()
        hl[f], lr[f] = min(hi[f], t), max(lo[f], t)
        stack += [(nodes["left"][n], lo, hl), (nodes["right"][n], lr, hi)]
    return boxes


def angle_gap(a, b):
    d = np.abs(a - b)
    return np.where(d <= PI, d, 2 * PI - d)


def box_distance(x, lo, hi, w, norm):
    gaps = np.zeros(3)
    for a in range(3):
        if lo[a] <= x[a] <= hi[a]:
            continue
        if a < 2:
            gaps[a] = lo[a] - x[a] if x[a] < lo[a] else x[a] - hi[a]
        else:
            gaps[a] = min(angle_gap(x[a], lo[a]), angle_gap(x[a], hi[a]))
    t = w * gaps
    return np.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2) if norm == "l2" else t.max()


def point_distance(a, b, w, norm):
    g = np.abs(a - b)
    g[..., 2] = angle_gap(a[..., 2], b[..., 2])
    t = w * g
    return np.sqrt((t ** 2).sum(axis=-1)) if norm == "l2" else t.max(axis=-1)


_boxes = {}


def brute_label_distances(tree, x, controller, w, norm):
    """Distance from x to the nearest box of every label (inf: none), scanning every leaf box."""
    key = (id(tree), controller)
    if key not in _boxes:
        _boxes[key] = leaf_boxes(tree, controller)
    out = np.full(tree.n_classes_, np.inf)
    for lo, hi, label in _boxes[key]:
        out[label] = min(out[label], box_distance(x, lo, hi, w, norm))
    return out


def brute_support_distances(tree, x, controller, w, norm, share):
    """Distance from x to the nearest leaf box in every label's support region: the leaf's own
    label, and every label with a training count > 0 and at least `share` of the leaf's samples."""
    counts = tree.tree_.nodes["class_counts"]
    out = np.full(tree.n_classes_, np.inf)
    for lo, hi, label, leaf in leaf_boxes(tree, controller, with_leaf=True):
        d = box_distance(x, lo, hi, w, norm)
        total = counts[leaf].sum()
        for y in range(tree.n_classes_):
            if y == label or (counts[leaf][y] > 0 and counts[leaf][y] >= share * total):
                out[y] = min(out[y], d)
    return out
