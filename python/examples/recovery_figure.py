#!/usr/bin/python3
"""Trains a small monitor, runs one episode under a failure with each policy, and draws the
paper's trajectory figure: the map, the reference, the uncorrected path (red), the dt-only path
(magenta) and the full approach (green), with a cross where a robot collided.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/recovery_figure.py \
        --scenario tests/recovery/data/corridor.yaml --failure wind --out wind.png

Runs headless (matplotlib's Agg backend). The model is trained on the scenario's fit and
calibration episodes (--episodes, --calibration-episodes per failure label override them; at
miscoverage a the plausible sets and the conformal tubes need at least (1 - a) / a calibration
episodes per label, and training refuses fewer: see --plausible-alpha and --bounds max). --model
DIR loads a model from `dtmr train` instead of training one.
"""
import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

import dtmr  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
POLICIES = [("none", "knn", "no correction", "#d62728"),
            ("dt-only", "knn", "DT only", "#e377c2"),
            ("full", "knn", "full approach", "#2ca02c")]


def draw(ax, scenario, episodes, title):
    ax.add_patch(Polygon(scenario.workspace, closed=True, fill=False, edgecolor="black", lw=1.5))
    for name, obstacle in zip(scenario.obstacle_names, scenario.obstacles):
        ax.add_patch(Polygon(obstacle, closed=True, facecolor="0.6", edgecolor="0.3"))
    ref = scenario.reference
    ax.plot(ref[:, 0], ref[:, 1], "--", color="0.4", lw=1, label="reference")
    for (policy, _, label, color), ep in zip(POLICIES, episodes):
        xy = ep.trajectory
        outcome = ("collided" if ep.collided else
                   f"goal at {ep.time_to_goal:.1f} s" if ep.reached_goal else "no goal")
        ax.plot(xy[:, 0], xy[:, 1], color=color, lw=2, label=f"{label} ({outcome})")
        if ep.collided:
            ax.plot(*ep.collision_point, "x", color=color, ms=12, mew=3)
    ax.plot(*scenario.start[:2], "o", color="black")
    if scenario.goal is not None:
        ax.plot(*scenario.goal, "*", color="black", ms=14)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, fontsize=9, frameon=False)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper_sim.yaml"))
    p.add_argument("--failure", default="f4")
    p.add_argument("--model", help="a model directory from `dtmr train` (default: train one)")
    p.add_argument("--episodes", type=int, default=0,
                   help="fit episodes per failure label (default: the scenario's)")
    p.add_argument("--calibration-episodes", type=int, default=0,
                   help="calibration episodes per failure label (default: the scenario's)")
    p.add_argument("--bounds", default="joint-conformal",
                   help="tube estimator: max, conformal or joint-conformal")
    p.add_argument("--plausible-alpha", type=float, default=0.0,
                   help="miscoverage of the plausible sets (default: the scenario's)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=0)
    p.add_argument("--out", default="trajectories.png")
    a = p.parse_args(argv)

    scenario = dtmr.Scenario.load(a.scenario)
    t0 = time.monotonic()
    if a.model:
        model = dtmr.Model.load(a.model, scenario)
    else:
        model = dtmr.train(scenario, episodes=a.episodes,
                           calibration_episodes=a.calibration_episodes, bounds=a.bounds,
                           seed=a.seed, threads=a.threads)
    print(f"model: {model} ({time.monotonic() - t0:.1f} s)")
    episodes = []
    for policy, uncertainty, label, _ in POLICIES:
        ep = dtmr.run(scenario, model, failure=a.failure, policy=policy,
                      uncertainty=uncertainty, seed=a.seed, plausible_alpha=a.plausible_alpha)
        print(f"{label:14s}: {ep}")
        episodes.append(ep)

    fig, (ax, bx) = plt.subplots(2, 1, figsize=(10, 8), gridspec_kw={"height_ratios": [3, 1]})
    draw(ax, scenario, episodes, f"{scenario.name} under {a.failure}")
    # The full approach's decisions over time: the deployed controller per period (the library,
    # 'stop' last), with the periods whose evidence was held across a switch shaded.
    full = episodes[-1]
    controllers = model.controllers
    chosen = [controllers.index(d["chosen"]) for d in full.decisions]
    bx.step(full.t, chosen, where="post", color="#2ca02c")
    held = [d["evidence"] == "held" for d in full.decisions]
    bx.fill_between(full.t, -0.5, len(controllers) - 0.5, where=held, step="post",
                    color="0.85", label="evidence held")
    bx.set_yticks(range(len(controllers)), controllers)
    bx.set_ylim(-0.5, len(controllers) - 0.5)
    bx.legend(loc="upper right", fontsize=8, frameon=False)
    bx.set_xlabel("t [s]")
    bx.set_ylabel("deployed")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")
    return episodes


if __name__ == "__main__":
    main()
