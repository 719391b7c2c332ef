#!/usr/bin/python3
"""Per-controller obstacle margins from each controller's own across-track deviations.

The rule (docs/scenarios.md, "Obstacle margins"):

  family(c) = {model(c)}, plus, when model(c) is a steering failure, nominal and every trained
              steering failure that leaves at least as much steering at the reference speed as
              model(c) does (retained = 1 - fraction, or 1 - gain v_ref for speed_steering_loss):
              the failures c must be safe for, because it is tuned for a worse one of the same
              kind. A wind or spin controller is not meant for a robot without them (it would
              steer against a push that is not there), so its family is its own failure;
  dev(c, f)  = the largest across-track deviation, over every plan of c in `--seeds` episodes under
              f (failure from t = 0, `dtmr simulate --onset 0 --plans`) and every step
              j = 1..K_s of the plan (K_s = recovery.safety_horizon / dt), of the true position at
              t + j dt from plan point p_j, measured along the unit normal of the plan's chord
              p_j -> p_{j+1} (the plan-chord frame of docs/certificates.md);
  margin(c)  = max over f in family(c) of dev(c, f), rounded up to the next centimetre, and at
              least --floor.

Because a margin changes the plans it is measured on, the measurement is repeated on a temporary
copy, at most `--iterate K` more times: each round raises every margin that does not cover the
deviations measured with it to the derived value, and the iteration stops when every margin covers
them (else the script names the ones that do not). Margins never shrink, so the result depends on
the start: `--start M` sets every MPC margin to M first; without it the scenario's own margins are
checked (and raised where they fall short). `--write` stores the
final margins into the scenario file (only the `safety_margin: X` of each MPC controller's line).

Example (docs/scenarios.md lists the commands behind the shipped margins):
  scripts/derive_margins.py --scenario scenarios/paper_sim.yaml --seeds 20 --quantile 0.95 \
      --start 0.05 --iterate 4 --write
"""
import argparse
import concurrent.futures
import csv
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

import yaml

STEERING = ("steering_loss", "speed_steering_loss")


def retained_steering(spec, v_ref):
    if spec["type"] == "steering_loss":
        return 1.0 - spec["fraction"]
    return 1.0 - spec["gain"] * v_ref


def reference_speed(s):
    if "reference_speed" in s:
        return s["reference_speed"]
    if "goal" in s:
        return 0.8 * s["robot"]["v_max"]
    ref = s["reference"]  # ellipse: the mean speed of a lap (Ramanujan's perimeter)
    a, b = ref["semi_axes"]
    h = ((a - b) / (a + b)) ** 2
    return math.pi * (a + b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h))) / ref["period"]


def families(s):
    v_ref = reference_speed(s)
    trained = {n: f for n, f in s.get("failures", {}).items() if f.get("train", True)}
    fam = {}
    for name, c in s["controllers"].items():
        if c["type"] != "mpc":
            continue
        model = c["model"]
        members = [model]
        spec = trained.get(model)
        if spec is not None and spec["type"] in STEERING:
            members.insert(0, "nominal")  # no steering loss: the mildest of the kind
            own = retained_steering(spec, v_ref)
            for other, ospec in trained.items():
                if other != model and ospec["type"] in STEERING and \
                        retained_steering(ospec, v_ref) >= own:
                    members.append(other)
        fam[name] = members
    return fam


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def across_deviations(run_dir, dt, k_s):
    """Per plan of one episode: max |across-track deviation| over its steps 1..k_s."""
    traj = read_rows(os.path.join(run_dir, "trajectory.csv"))
    true = {round(float(r["t"]) / dt): (float(r["x"]), float(r["y"])) for r in traj}
    plans = {}
    for r in read_rows(os.path.join(run_dir, "plans.csv")):
        plans.setdefault(round(float(r["t"]) / dt), []).append((float(r["x"]), float(r["y"])))
    scores = []
    for i, plan in plans.items():
        n = len(plan) - 1
        worst = 0.0
        for j in range(1, min(k_s, n) + 1):
            q = true.get(i + j)
            if q is None:
                break
            a, b = (plan[j], plan[j + 1]) if j < n else (plan[j - 1], plan[j])
            dx, dy = b[0] - a[0], b[1] - a[1]
            norm = math.hypot(dx, dy)
            if norm == 0:
                continue  # a stopped plan has no across direction
            dev = abs(-dy * (q[0] - plan[j][0]) + dx * (q[1] - plan[j][1])) / norm
            worst = max(worst, dev)
        scores.append(worst)
    return scores


def run_episode(dtmr, scenario, controller, failure, seed, out):
    cmd = [dtmr, "simulate", "--scenario", scenario, "--controller", controller, "--failure",
           failure, "--seed", str(seed), "--onset", "0", "--plans", "--out", out]
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {proc.returncode}: {proc.stderr.strip()}")
    return "COLLIDED" in proc.stdout


def measure(dtmr, scenario_path, seeds, jobs, workdir):
    s = yaml.safe_load(open(scenario_path))
    dt = s["dt"]
    k_s = round(s["recovery"]["safety_horizon"] / dt)
    fam = families(s)
    cells = [(c, f) for c, fs in fam.items() for f in fs]
    scores, collided = {}, {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = {}
        for c, f in cells:
            for seed in range(1, seeds + 1):
                out = os.path.join(workdir, f"{c}__{f}__{seed}")
                futures[pool.submit(run_episode, dtmr, scenario_path, c, f, seed, out)] = \
                    (c, f, out)
        for fut in concurrent.futures.as_completed(futures):
            c, f, out = futures[fut]
            collided[(c, f)] = collided.get((c, f), 0) + fut.result()
            scores.setdefault((c, f), []).extend(across_deviations(out, dt, k_s))
            shutil.rmtree(out)
    return s, fam, scores, collided, k_s


def quantile(values, q):
    """The ceil(q n)-th smallest value (q = 1: the maximum)."""
    v = sorted(values)
    return v[max(0, min(len(v) - 1, math.ceil(q * len(v)) - 1))]


def margins_of(fam, dev, floor):
    return {c: max(floor, math.ceil(max(dev[(c, f)] for f in fs) * 100 - 1e-9) / 100)
            for c, fs in fam.items()}


def write_margins(path, margins):
    text = open(path).read()
    for c, m in margins.items():
        pattern = re.compile(r"^(\s*" + re.escape(c) + r":\s*\{.*?safety_margin:\s*)[-0-9.eE]+",
                             re.M)
        text, n = pattern.subn(lambda mo: mo.group(1) + f"{m:.2f}", text)
        if n != 1:
            raise RuntimeError(f"{path}: controller {c}: found {n} 'safety_margin' lines")
    open(path, "w").write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dtmr", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                   "cli", "dtmr"))
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quantile", type=float, default=1.0,
                    help="the plan-score quantile a margin covers (1: the largest)")
    ap.add_argument("--floor", type=float, default=0.03, help="smallest margin [m]")
    ap.add_argument("--iterate", type=int, default=0,
                    help="re-measure this many times with the derived margins")
    ap.add_argument("--start", type=float,
                    help="set every MPC controller's margin to this before round 0 (default: "
                    "the scenario's margins)")
    ap.add_argument("--write", action="store_true", help="store the margins in the scenario")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory(prefix="dtmr_margins_") as workdir:
        current = os.path.join(workdir, os.path.basename(args.scenario))
        shutil.copy(args.scenario, current)
        if args.start is not None:
            write_margins(current, {c: args.start for c in families(yaml.safe_load(
                open(current)))})
        margins = None
        for round_ in range(args.iterate + 1):
            s, fam, scores, collided, k_s = measure(args.dtmr, current, args.seeds, args.jobs,
                                                    workdir)
            dev = {cell: quantile(v, args.quantile) for cell, v in scores.items()}
            used = {c: s["controllers"][c]["params"]["safety_margin"] for c in fam}
            derived = margins_of(fam, dev, args.floor)
            print(f"round {round_}: K_s = {k_s} steps, {args.seeds} episodes per pair, "
                  f"quantile {args.quantile}")
            print("| controller | family | margin used [m] | across-track deviation per failure "
                  "[m] | derived margin [m] |")
            print("|---|---|---|---|---|")
            for c, fs in fam.items():
                devs = ", ".join(f"{f} {dev[(c, f)]:.3f}" +
                                 (f" ({collided[(c, f)]} collided)" if collided[(c, f)] else "")
                                 for f in fs)
                print(f"| {c} | {', '.join(fs)} | {used[c]:.2f} | {devs} | {derived[c]:.2f} |")
            # Margins only grow from round to round, so the iteration stops at margins that cover
            # the deviations measured with them.
            margins = {c: max(used[c], derived[c]) for c in fam}
            short = [c for c in fam if used[c] + 1e-9 < derived[c]]
            if not short:
                print("every margin covers the deviations measured with it")
                margins = used
                break
            if round_ < args.iterate:
                write_margins(current, margins)
        else:
            if short:
                print("margins used that do not cover the deviations measured with them: " +
                      ", ".join(short))
        if args.write:
            write_margins(args.scenario, margins)
            print(f"wrote the derived margins into {args.scenario}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
