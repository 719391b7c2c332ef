"""dtmr.reach: exact reachable sets of a plan and their closed-set safety test (reach/).

    rs = dtmr.reach.reachable_set_for(scenario, model, "c0", "wind", episode.plans[40])
    result = dtmr.reach.decide(rs, scenario)          # or a dtmr.reach.FreeSpace(scenario)
    result["verdict"], result["separations"]          # exact witnesses (fractions.Fraction)
    rs.pieces, rs.boxes["corners"]                    # float arrays, for drawing

    rs = dtmr.reach.reachable_set(plan, sigma_a, sigma_b, robot_radius, chord_margin,
                                  frame="axes", footprint="disc16")   # from its parts

A reachable set (the v2 tubes of docs/certificates.md): box k is the deviation tube around plan
position k, on the world axes or along and across the plan's chord; piece k is the hull of boxes k
and k+1 plus the footprint (the robot's disc grown by the failure's chord margin, as an exact
circumscribed polygon). reachable_set_for() takes the tube from a model's deviation bounds (in the
model's frame) and the chord margin from the failure's motion bounds, with the footprint of the
run-time loop and the certifier. Everything that decides is exact (CGAL Epeck on the exact values
of the doubles; touching counts as a collision); the float arrays are rounded, for drawing.
"""
import math

import numpy as np

from ._dtmr.reach import (Footprint, FreeSpace, ReachableSet, decide, motion_bounds,
                          reachable_set)

__all__ = ["Footprint", "FreeSpace", "ReachableSet", "decide", "footprint_for", "motion_bounds",
           "reachable_set", "reachable_set_for", "safety_steps"]


def safety_steps(scenario):
    """The run-time loop's safety horizon in pieces: round(recovery.safety_horizon / dt) (at
    least 1), or the whole horizon N when the scenario sets none."""
    horizon = scenario.recovery["safety_horizon"]
    if horizon > 0:
        return max(1, int(math.floor(horizon / scenario.dt + 0.5)))
    return scenario.horizon_steps


def footprint_for(scenario, failure, shape="disc16"):
    """The footprint of `failure` as the loop and the certifier build it: the scenario's robot
    radius grown by the failure's exact chord margin."""
    return Footprint(scenario.robot["radius"], motion_bounds(scenario, failure)["chord_margin"],
                     shape)


def reachable_set_for(scenario, model, controller, failure, prediction, steps=None,
                      footprint="disc16"):
    """The reachable set of `controller`'s plan `prediction` ((N+1, 2) or (N+1, 3)) under
    `failure`: the tube sigma[controller][failure] of the model's deviation bounds, in the
    model's bounds_frame ('axes' or 'plan-chord'), and the footprint of the scenario's robot
    grown by the failure's exact chord margin ('disc16', as the run-time loop and the certifier,
    or 'disc12', 'disc8', 'square').

    steps: build only the first `steps` pieces (the loop's safety horizon is
    safety_steps(scenario)); default all N. Raises KeyError if the model has no bounds for the
    pair, ValueError if they are unbounded (conformal tubes with too few calibration episodes:
    the loop and the certifier answer 'unknown') or if the plan's length differs from theirs."""
    sigma_a, sigma_b = model.sigma(controller, failure)
    if not (np.all(np.isfinite(sigma_a)) and np.all(np.isfinite(sigma_b))):
        raise ValueError(f"the model's deviation bounds for controller '{controller}' under "
                         f"failure '{failure}' are unbounded (too few calibration episodes for "
                         "its level): no reachable set")
    prediction = np.asarray(prediction)
    if prediction.ndim != 2 or prediction.shape[0] != len(sigma_a):
        raise ValueError(f"prediction has shape {prediction.shape}; the model's tubes have "
                         f"{len(sigma_a)} steps (N+1 rows expected)")
    margin = motion_bounds(scenario, failure)["chord_margin"]
    return reachable_set(prediction, sigma_a, sigma_b, scenario.robot["radius"], margin,
                         frame=model.bounds_frame, footprint=footprint, pieces=steps)
