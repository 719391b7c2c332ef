"""dtmr.trees: the decision-tree monitor with a scikit-learn-shaped API.

A tree classifies alpha = [dx, dy, dtheta] together with the controller deployed (a categorical
feature with subset splits, docs/trees.md). X is always (n, 3) (dx, dy, dtheta); the controller is
passed separately as ``controller=``: one name for every row, one name (or integer code) per row,
or nothing when the tree has a single controller.

What is exact: the boundary distance is computed on the tree's own box partition with its exact
thresholds (no sampling); distances are evaluated in double precision (a few ulps), and the
labels within a radius are counted conservatively for that rounding. See docs/trees.md.

Arrays: X of dtype float64 and C order is used in place (no copy); other real dtypes are
converted. Non-real dtypes raise TypeError, wrong shapes and non-finite values ValueError.
"""
import json
from typing import NamedTuple, Optional

import numpy as np

from . import _dtmr

_core = _dtmr.trees

__all__ = ["DecisionTree", "from_sklearn", "wrap_angle", "BoundaryDistance", "PerturbationSet"]

DEFAULT_CONTROLLER = "default"


def wrap_angle(angle):
    """Wraps angles to (-pi, pi] (the convention of dtheta); scalars stay scalars."""
    out = _core.wrap_angle(angle)
    return float(out) if np.ndim(angle) == 0 else out


class BoundaryDistance(NamedTuple):
    """Result of DecisionTree.boundary_distance (one entry per row of X).

    distance: distance to the nearest point the tree labels differently from `label`
      (inf if there is none); witness: (n, 3), a point of that other region (NaN if none);
    nearest_label: the class predicted at the witness; witness_verified: the tree predicts
      nearest_label at the witness (checked by prediction); within: (n, n_classes) bool, the
      classes within `radius` (None without a radius).
    """
    distance: np.ndarray
    witness: np.ndarray
    nearest_label: np.ndarray
    witness_verified: np.ndarray
    within: Optional[np.ndarray]


class PerturbationSet(NamedTuple):
    """Result of DecisionTree.perturbation_set (the paper's kNN scheme), one entry per row.

    plausible: (n, n_classes) bool, the labels of the training samples within `radius`;
    delta: delta*, the perturbation distance of the nearest training sample; radius:
    max(delta*, distance to that sample); nearest_sample: its index in the training set;
    samples_within: how many training samples lie within the radius.
    """
    plausible: np.ndarray
    delta: np.ndarray
    radius: np.ndarray
    nearest_sample: np.ndarray
    samples_within: np.ndarray


def _controller_codes(names, controller, n):
    """Codes for `controller`: None (single-controller tree), a name, names or integer codes."""
    if controller is None:
        if len(names) == 1:
            return np.zeros(1, dtype=np.int32)
        raise ValueError(f"this tree has controllers {names}: pass controller= (one name, or "
                         "one name or code per row)")
    if isinstance(controller, str):
        try:
            return np.array([names.index(controller)], dtype=np.int32)
        except ValueError:
            raise ValueError(f"unknown controller {controller!r} (known: {names})") from None
    arr = np.asarray(controller)
    if arr.dtype.kind in "iu":
        return arr  # range-checked in C++
    if arr.dtype.kind not in "UO":
        raise TypeError(f"controller must be names (str) or integer codes, got dtype {arr.dtype}")
    arr = arr.astype(str)
    uniques, inverse = np.unique(arr, return_inverse=True)
    table = {name: i for i, name in enumerate(names)}
    unknown = [u for u in uniques if u not in table]
    if unknown:
        raise ValueError(f"unknown controller(s) {unknown} (known: {names})")
    return np.array([table[u] for u in uniques], dtype=np.int32)[inverse].reshape(arr.shape)


class DecisionTree:
    """A CART decision tree over alpha = [dx, dy, dtheta] and the controller (dtmr's own).

    Parameters follow scikit-learn's DecisionTreeClassifier: criterion ('gini' or 'entropy'),
    max_depth (None: unlimited), min_samples_leaf, min_samples_split, class_weight (None, a dict
    {class: weight} or 'balanced'). Fitting is deterministic (no random_state): ties go to the
    first candidate split (docs/trees.md).

    After fit (or from_sklearn, Model.tree, DecisionTree.load): classes_, n_classes_,
    controllers_, n_features_in_ (3), metric_weights_ (1 / training std per axis, the default
    weights of both uncertainty schemes), tree_ (the C++ core; tree_.nodes holds the nodes as
    arrays).
    """

    def __init__(self, criterion="gini", max_depth=None, min_samples_leaf=1, min_samples_split=2,
                 class_weight=None):
        self.criterion = criterion
        self.max_depth = max_depth
        self.min_samples_leaf = min_samples_leaf
        self.min_samples_split = min_samples_split
        self.class_weight = class_weight
        self.tree_ = None
        self._boundary = {}
        self._knn = {}

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def _from_core(cls, core, classes=None):
        tree = cls()
        tree._set_core(core, classes)
        return tree

    def _set_core(self, core, classes=None):
        self.tree_ = core
        names = list(core.label_names)
        self.classes_ = np.asarray(names) if classes is None else np.asarray(classes)
        if len(self.classes_) != len(names):
            raise ValueError(f"{len(self.classes_)} classes for a tree of {len(names)} labels")
        self._boundary = {}
        self._knn = {}
        self._class_counts = core.nodes["class_counts"]

    def fit(self, X, y, controller=None):
        """Fits the tree on X (n, 3) = [dx, dy, dtheta] (dtheta in (-pi, pi]) with labels y (n,)
        of any type (classes_ = np.unique(y)) and the controller per row (names; None: one
        controller named 'default'). Returns self."""
        y = np.asarray(y)
        if y.ndim != 1:
            raise ValueError(f"y must have shape (n,), got {y.shape}")
        classes, y_codes = np.unique(y, return_inverse=True)
        label_names = [str(c) for c in classes]
        if len(set(label_names)) != len(label_names):
            raise ValueError("class labels are not unique as strings")
        n = len(y)
        if controller is None:
            controllers, c_codes = [DEFAULT_CONTROLLER], np.zeros(1, dtype=np.int32)
        elif isinstance(controller, str):
            controllers, c_codes = [controller], np.zeros(1, dtype=np.int32)
        else:
            c = np.asarray(controller)
            if c.dtype.kind not in "UO":
                raise TypeError(f"controller must be names (str), got dtype {c.dtype}")
            controllers, c_codes = np.unique(c.astype(str), return_inverse=True)
            controllers = list(controllers)
            if len(c_codes) != n:
                raise ValueError(f"controller has {len(c_codes)} entries for {n} rows")
        samples = _core.Samples.from_arrays(X, c_codes.astype(np.int32), y_codes.astype(np.int32),
                                            controllers, label_names)
        core = _core.Tree.fit(samples, criterion=self.criterion,
                              max_depth=-1 if self.max_depth is None else int(self.max_depth),
                              min_samples_leaf=int(self.min_samples_leaf),
                              min_samples_split=int(self.min_samples_split),
                              class_weights=self._class_weights(classes, y_codes))
        self._set_core(core, classes)
        return self

    _PARAMS = ("criterion", "max_depth", "min_samples_leaf", "min_samples_split", "class_weight")

    def get_params(self, deep=True):
        """The constructor's parameters (scikit-learn's estimator convention)."""
        return {name: getattr(self, name) for name in self._PARAMS}

    def set_params(self, **params):
        """Sets constructor parameters (scikit-learn's estimator convention); returns self."""
        for name, value in params.items():
            if name not in self._PARAMS:
                raise ValueError(f"unknown parameter {name!r} (known: {list(self._PARAMS)})")
            setattr(self, name, value)
        return self

    def score(self, X, y, controller=None):
        """Mean accuracy of predict(X, controller) against y."""
        return float(np.mean(self.predict(X, controller) == np.asarray(y)))

    def _class_weights(self, classes, y_codes):
        w = self.class_weight
        if w is None:
            return []
        if isinstance(w, str):
            if w != "balanced":
                raise ValueError(f"class_weight must be None, a dict or 'balanced', got {w!r}")
            counts = np.bincount(y_codes, minlength=len(classes))
            return list(len(y_codes) / (len(classes) * counts.astype(float)))
        return [float(w.get(c, 1.0)) for c in classes.tolist()]

    @classmethod
    def load(cls, path):
        """Reads tree.json (strict; dtmr.InputError names the key)."""
        return cls._from_core(_core.Tree.load(path))

    @classmethod
    def from_json(cls, document):
        """From tree.json as a dict or text."""
        text = document if isinstance(document, str) else json.dumps(document)
        return cls._from_core(_core.Tree.from_json(text))

    def save(self, path):
        """Writes tree.json (atomically); `dtmr tree predict|margin` and Model directories read it."""
        self._core().save(path)

    def to_json(self):
        """tree.json as a dict."""
        return json.loads(self._core().to_json())

    # -- attributes ---------------------------------------------------------------------------
    def _core(self):
        if self.tree_ is None:
            raise ValueError("this DecisionTree is not fitted yet: call fit(X, y, controller=...)")
        return self.tree_

    @property
    def n_classes_(self):
        return len(self.classes_)

    @property
    def n_features_in_(self):
        return 3

    @property
    def controllers_(self):
        return list(self._core().controller_names)

    @property
    def metric_weights_(self):
        return self._core().metric_weights

    def get_depth(self):
        """The depth of the fitted tree (a leaf alone: 0)."""
        return self._core().depth

    def get_n_leaves(self):
        """The number of leaves of the fitted tree."""
        return self._core().num_leaves

    def _codes(self, controller, n):
        return _controller_codes(self.controllers_, controller, n)

    # -- prediction ---------------------------------------------------------------------------
    def predict(self, X, controller=None):
        """The class of every row of X (n, 3) under its controller, (n,)."""
        core, X = self._core(), _as_rows(X)
        return self.classes_[core.predict(X, self._codes(controller, len(X)))]

    def apply(self, X, controller=None):
        """The leaf (node id) of every row, (n,)."""
        X = _as_rows(X)
        return self._core().apply(X, self._codes(controller, len(X)))

    def predict_proba(self, X, controller=None):
        """Class frequencies of the training samples in each row's leaf, (n, n_classes)."""
        leaves = self.apply(X, controller)
        counts = self._class_counts[leaves].astype(float)
        totals = counts.sum(axis=1, keepdims=True)
        return np.divide(counts, totals, out=np.zeros_like(counts), where=totals > 0)

    def explain(self, x, controller=None):
        """The explanation E(t) of one observation x = [dx, dy, dtheta]: a dict with label (the
        class), leaf, text ('dx > 0.01 and dy <= -0.2 and controller = c4'), lower and upper (the
        path's tightest bounds per axis, lower < x <= upper, +-inf where unbounded) and
        controllers (the controller names the path allows, None if it does not split on them)."""
        codes = self._codes(controller, 1)
        if len(codes) != 1:
            raise ValueError("explain takes one observation and one controller")
        e = self._core().explain(x, int(codes[0]))
        e["label"] = self.classes_[e["label"]]
        if e["controllers"] is not None:
            names = self.controllers_
            e["controllers"] = [names[c] for c in e["controllers"]]
        return e

    # -- uncertainty --------------------------------------------------------------------------
    def _boundary_query(self, norm, weights, support_share=None):
        key = (norm, None if weights is None else tuple(np.asarray(weights, dtype=float)),
               support_share)
        q = self._boundary.get(key)
        if q is None:
            q = _core.BoundaryQuery(self._core(), norm=norm, weights=weights,
                                    support_share=support_share)
            self._boundary[key] = q
        return q

    def boundary_distance(self, X, label=None, controller=None, norm="l2", weights=None,
                          radius=None):
        """Exact distance from each row of X to the tree's decision boundary, with a witness.

        label: None (each row's predicted class), one class, or one class per row (e.g. the true
        labels): the distance to the nearest point the tree does not label `label`; a row the
        tree already labels otherwise has distance 0 and is its own witness. norm: 'l2' or
        'linf'; weights: per-axis weights (default metric_weights_, 1 / training std; dtheta is
        compared circularly); radius: also return the classes within this distance. Rows of X
        must be finite with dtheta in (-pi, pi]. Returns a BoundaryDistance.
        """
        X = _as_rows(X)
        codes = self._codes(controller, len(X))
        r = self._boundary_query(norm, weights).query(
            X, codes, radius=0.0 if radius is None else float(radius))
        classes = self.classes_
        result = BoundaryDistance(
            distance=r["distance"], witness=r["witness"],
            nearest_label=_classes_of(classes, r["nearest_label"]),
            witness_verified=r["witness_verified"],
            within=r["within"] if radius is not None else None)
        if label is None:
            return result
        wanted = np.asarray(label)
        if wanted.ndim > 1 or (wanted.ndim == 1 and len(wanted) != len(X)):
            raise ValueError(f"label must be one class or one per row of X, got shape "
                             f"{wanted.shape}")
        unknown = np.setdiff1d(np.unique(wanted), classes)
        if len(unknown):
            raise ValueError(f"label {unknown.tolist()} is not a class of this tree "
                             f"(classes_: {classes.tolist()})")
        predicted = classes[r["label"]]
        outside = predicted != wanted
        if outside.any():
            result.distance[outside] = 0.0
            result.witness[outside] = X[outside]
            result.nearest_label[outside] = predicted[outside]
            result.witness_verified[outside] = True
        return result

    def label_distances(self, X, controller=None, norm="l2", weights=None, support_share=None):
        """Distance from each row of X to the nearest region of every class, (n, n_classes):
        0 for the predicted class, inf for a class with no region under that controller.
        support_share in (0, 1]: a class's region is also every leaf where it makes up at least
        that share of the training samples (its support; None: the decision regions), as the
        boundary scheme's plausible sets with training.boundary_support_share."""
        X = _as_rows(X)
        return self._boundary_query(norm, weights, support_share).all_labels(
            X, self._codes(controller, len(X)))

    def perturbation_set(self, X, controller=None, neighbors=10, norm="l2", weights=None,
                         train=None):
        """The paper's kNN perturbation scheme: for each row, delta* (the perturbation distance
        of the nearest training sample, the radius of the smallest ball around it holding
        `neighbors` samples) and the plausible classes, those of the training samples within
        max(delta*, distance to that sample). Only samples of the row's controller count.

        train: (X, y, controller) of the training set; default the samples the tree was fit on
        (a Model's tree: the model's samples). weights: default metric_weights_. The run-time
        loop also counts the detection itself as plausible. Returns a PerturbationSet.
        """
        X = _as_rows(X)
        if weights is None:
            weights = self.metric_weights_
        key = (int(neighbors), norm, tuple(np.asarray(weights, dtype=float)))
        # The scheme on the tree's own samples is cached per settings; on an explicit training
        # set, the last one is kept together with that set (compared by identity).
        if train is None:
            knn = self._knn.get(key)
            if knn is None:
                samples = self._core().samples
                if samples is None:
                    raise ValueError("this tree has no training samples (from_sklearn or load): "
                                     "pass train=(X, y, controller)")
                knn = self._knn[key] = _core.KnnPerturbation(samples, neighbors=int(neighbors),
                                                             norm=norm, weights=weights)
        else:
            last = self._knn.get("explicit")
            if last is not None and last[0] == key and last[1] is train:
                knn = last[2]
            else:
                knn = _core.KnnPerturbation(self._samples(*train), neighbors=int(neighbors),
                                            norm=norm, weights=weights)
                self._knn["explicit"] = (key, train, knn)
        r = knn.query(X, self._codes(controller, len(X)))
        return PerturbationSet(plausible=r["plausible"], delta=r["delta"], radius=r["radius"],
                               nearest_sample=r["nearest_sample"],
                               samples_within=r["samples_within"])

    def _samples(self, X, y, controller):
        """Training samples in this tree's vocabulary (classes_ and controllers_)."""
        y = np.asarray(y)
        table = {c: i for i, c in enumerate(self.classes_.tolist())}
        try:
            y_codes = np.array([table[v] for v in y.tolist()], dtype=np.int32)
        except KeyError as e:
            raise ValueError(f"train: label {e.args[0]!r} is not a class of this tree") from None
        codes = self._codes(controller, len(y_codes))
        if len(codes) == 1:
            codes = np.repeat(codes, len(y_codes))
        return _core.Samples.from_arrays(X, codes.astype(np.int32), y_codes, self.controllers_,
                                         list(self._core().label_names))

    def __repr__(self):
        if self.tree_ is None:
            return "DecisionTree(unfitted)"
        return (f"DecisionTree({self.get_n_leaves()} leaves, depth {self.get_depth()}, "
                f"classes {list(self.classes_)}, controllers {self.controllers_})")


def _classes_of(classes, codes):
    """classes[codes], with None where the code is -1 (no such class)."""
    if (codes >= 0).all():
        return classes[codes]
    out = classes.astype(object)[np.maximum(codes, 0)]
    out[codes < 0] = None
    return out


def _as_rows(X):
    """X as an (n, 3) array without copying float64 C-order input (checked again in C++)."""
    a = np.asarray(X)
    if a.dtype.kind not in "fiu":
        raise TypeError(f"X must hold real numbers (float or int), got dtype {a.dtype}")
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"X must have shape (n, 3) [dx, dy, dtheta], got {a.shape}")
    return a


def from_sklearn(clf, controllers=None, feature_names=None, metric_weights=None,
                 exact_float32=True):
    """A dtmr DecisionTree from a fitted scikit-learn DecisionTreeClassifier.

    feature_names: the classifier's columns, each 'dx', 'dy', 'dtheta', 'controller' (the
    controller as an ordinal code) or 'controller=NAME' (one-hot); default clf.feature_names_in_
    if it was fit on named columns, else ['dx', 'dy', 'dtheta'] (+ 'controller' for a fourth
    column). controllers: the controller names (required when a column is the controller; else
    one controller named 'default'). metric_weights: {'dx': w, 'dy': w, 'dtheta': w} (default 1).

    exact_float32: scikit-learn compares float32(x) <= t; each threshold becomes the largest
    double t' with x <= t' exactly when float32(x) <= t, so that predict() on float64 input
    returns exactly what clf.predict() returns (scripts/sklearn_to_dtmr.py, whose conversion this
    is). classes_ is clf.classes_.
    """
    from . import _sklearn_export

    n = int(clf.n_features_in_)
    if feature_names is None:
        if hasattr(clf, "feature_names_in_"):
            feature_names = [str(f) for f in clf.feature_names_in_]
        elif n == 3:
            feature_names = ["dx", "dy", "dtheta"]
        elif n == 4:
            feature_names = ["dx", "dy", "dtheta", "controller"]
        else:
            raise ValueError(f"the classifier has {n} features: pass feature_names= (dx, dy, "
                             "dtheta, controller or controller=NAME per column)")
    feature_names = list(feature_names)
    uses_controller = any(f == "controller" or f.startswith("controller=") for f in feature_names)
    if controllers is None:
        if "controller" in feature_names:
            raise ValueError("the classifier has an ordinal 'controller' column: pass "
                             "controllers= (the name of each code, in code order)")
        controllers = ([f[len("controller="):] for f in feature_names
                        if f.startswith("controller=")] if uses_controller
                       else [DEFAULT_CONTROLLER])
    doc = _sklearn_export.export_tree(clf, feature_names, list(controllers), metric_weights,
                                      exact_float32=exact_float32)
    return DecisionTree._from_core(_core.Tree.from_json(json.dumps(doc), "<from_sklearn>"),
                                   classes=clf.classes_)
