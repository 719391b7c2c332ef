"""dtmr.reach: exact reachable sets of a plan and their closed-set safety test (reach/).

    rs = dtmr.reach.reachable_set(plan[:, :2], sigma_x, sigma_y, robot_radius, chord_margin)
    result = dtmr.reach.decide(rs, scenario)          # or a dtmr.reach.FreeSpace(scenario)
    result["verdict"], result["separations"]          # exact witnesses (fractions.Fraction)

reachable_set_for() takes sigma from a model's deviation bounds and the chord margin from the
failure's motion bounds, as the run-time loop and the certifier do. Everything that decides is
exact (CGAL Epeck on the exact values of the doubles; touching counts as a collision); the float
arrays (pieces, boxes) are rounded and meant for drawing.
"""
import numpy as np

from ._dtmr.reach import FreeSpace, ReachableSet, decide, motion_bounds, reachable_set

__all__ = ["FreeSpace", "ReachableSet", "decide", "motion_bounds", "reachable_set",
           "reachable_set_for"]


def reachable_set_for(scenario, model, controller, failure, prediction, steps=None):
    """The reachable set of `controller`'s plan `prediction` ((N+1, 2) or (N+1, 3)) under
    `failure`: sigma[controller][failure] from the model, the robot radius of the scenario and the
    failure's exact chord margin. steps: check only the first `steps` pieces (the loop's safety
    horizon); default all N. The model's tubes must be in the 'axes' frame (the boxes here are
    axis-aligned; the loop itself answers 'unknown' for another frame)."""
    if model.bounds_frame != "axes":
        raise ValueError(f"the model's tubes are in the '{model.bounds_frame}' frame; "
                         "reachable_set_for builds axis-aligned boxes only")
    sigma_x, sigma_y = model.sigma(controller, failure)
    prediction = np.asarray(prediction)
    if steps is not None:
        k = int(steps) + 1
        prediction, sigma_x, sigma_y = prediction[:k], sigma_x[:k], sigma_y[:k]
    return reachable_set(prediction, sigma_x, sigma_y, scenario.robot["radius"],
                         motion_bounds(scenario, failure)["chord_margin"])
