"""dtmr: Decision-Tree Monitoring and Recovery for robots with uncertain failure detection.

The Python face of the C++ toolkit (python/README.md):

    import dtmr
    scenario = dtmr.Scenario.load("scenarios/paper_sim.yaml")
    model = dtmr.Model.load("model")                           # or dtmr.train(scenario, ...)
    episode = dtmr.run(scenario, model, failure="f4", policy="full", seed=1)
    episode.trajectory, episode.inputs, episode.plans          # numpy arrays
    episode.decisions                                          # the loop's records (dicts)

    loop = dtmr.RecoveryLoop(scenario, model, policy="full")   # in a robot's own loop:
    action, decision = loop.act(observed_state, t)             # once per control period
    loop.notify_applied(applied_input)                         # what the robot applied

    report = dtmr.audit(scenario, model, episodes=200)         # `dtmr audit`

Submodules: dtmr.trees (the decision-tree monitor, scikit-learn-shaped; from_sklearn),
dtmr.reach (exact reachable sets and their safety test). dtmr.check re-validates certificates
with the independent checker. Bad input raises dtmr.InputError (a ValueError carrying file,
line and key); wrong array dtypes raise TypeError, wrong shapes ValueError. Long calls release
the GIL.
"""
from . import _dtmr
from ._dtmr import (AuditReport, Episode, InputError, Model, Plant, RecoveryLoop, Scenario,
                    __version__, audit, check, run, simulate, train)
from . import reach, trees

__all__ = ["AuditReport", "Episode", "InputError", "Model", "Plant", "RecoveryLoop", "Scenario",
           "audit", "check", "reach", "run", "simulate", "train", "trees", "__version__"]


def _model_tree(self):
    """The model's decision tree as a dtmr.trees.DecisionTree (shares the model's memory; its
    perturbation_set uses the model's samples)."""
    return trees.DecisionTree._from_core(self.tree_core)


Model.tree = property(_model_tree)
