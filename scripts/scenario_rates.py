#!/usr/bin/python3
"""Collision and goal rates of fixed controllers under failures, by looping `dtmr simulate`.

For every (controller, failure) cell and every seed it runs one closed-loop episode
(`dtmr simulate --scenario S --controller C --failure F --seed N [--onset T]`) and reads its
summary.json. It prints (and with --csv / --md writes) per cell: episodes, collision rate and goal
rate with Wilson 95% intervals, min / median of min_clearance, mean path error, and for a patrol
the mean of each lap's path error (`lap_path_errors`). The same seeds are used in every cell.

Onsets: `--onset scenario` (default) uses the scenario's failure_onset; `--onset T` a fixed time;
`--onset uniform:A:B` draws one onset per seed, U[A, B], from a generator seeded by the seed alone
(so every cell sees the same onset for a given seed).

Example (docs/scenarios.md lists the exact commands behind the recorded tables):
  scripts/scenario_rates.py --scenario scenarios/paper_sim.yaml --cells c0:f1,c1:f1 --seeds 50
"""
import argparse
import concurrent.futures
import csv
import json
import math
import os
import random
import statistics
import subprocess
import sys
import tempfile


def wilson(k, n, z=1.96):
    """The Wilson score interval of k successes in n (common/statistics.hpp's WilsonInterval)."""
    if n == 0:
        return (float("nan"),) * 3
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return p, max(0.0, centre - half), min(1.0, centre + half)


def onset_for(spec, seed):
    if spec == "scenario":
        return None
    if spec.startswith("uniform:"):
        _, a, b = spec.split(":")
        return random.Random(int(seed)).uniform(float(a), float(b))
    return float(spec)


def run_one(dtmr, scenario, controller, failure, seed, onset, workdir):
    out = os.path.join(workdir, f"{controller}__{failure}__{seed}")
    cmd = [dtmr, "simulate", "--scenario", scenario, "--controller", controller, "--failure",
           failure, "--seed", str(seed), "--out", out]
    if onset is not None:
        cmd += ["--onset", repr(onset)]
    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {proc.returncode}: {proc.stderr.strip()}")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    summary["onset_used"] = onset
    return controller, failure, seed, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dtmr", default=os.path.join(os.path.dirname(__file__), "..", "build",
                                                   "cli", "dtmr"))
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--cells", required=True,
                    help="comma-separated controller:failure pairs, e.g. c0:f1,c1:nominal")
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--seed0", type=int, default=1, help="first seed (seeds seed0..seed0+N-1)")
    ap.add_argument("--onset", default="scenario", help="scenario | T | uniform:A:B")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--csv", help="write one row per episode here")
    ap.add_argument("--md", help="write the table (markdown) here")
    ap.add_argument("--table-from", help="re-tabulate the rows of a CSV written by --csv (and "
                    "patched, e.g. with re-run seeds) instead of running episodes")
    args = ap.parse_args()

    cells = [tuple(c.split(":")) for c in args.cells.split(",") if c]
    if args.table_from:
        with open(args.table_from) as f:
            rows = list(csv.DictReader(f))
        for r in rows:
            r["seed"] = int(r["seed"])
            for key in ("collided", "reached_goal"):
                r[key] = int(r[key])
            for key in ("min_clearance", "mean_path_error"):
                r[key] = float(r[key])
        return print_table(cells, rows, args.md)
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    results = {cell: [] for cell in cells}
    with tempfile.TemporaryDirectory(prefix="dtmr_rates_") as workdir:
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(run_one, args.dtmr, args.scenario, c, f, s,
                                   onset_for(args.onset, s), workdir)
                       for (c, f) in cells for s in seeds]
            for fut in concurrent.futures.as_completed(futures):
                c, f, s, summary = fut.result()
                results[(c, f)].append((s, summary))

    rows = []
    for cell in cells:
        for s, summary in sorted(results[cell], key=lambda r: r[0]):
            rows.append({"controller": cell[0], "failure": cell[1], "seed": s,
                         "onset": summary["onset_used"], "collided": int(summary["collided"]),
                         "reached_goal": int(summary["reached_goal"]),
                         "min_clearance": summary["min_clearance"],
                         "mean_path_error": summary["mean_path_error"],
                         "lap_path_errors": ";".join(
                             f"{e:.4f}" for e in summary.get("lap_path_errors", []))})
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)

    return print_table(cells, rows, args.md)


def print_table(cells, rows, md):
    lines = ["| controller | failure | n | collided [95% CI] | goal [95% CI] | min clearance "
             "(min / median) [m] | mean path error [m] | lap path errors [m] |",
             "|---|---|---|---|---|---|---|---|"]
    for cell in cells:
        rs = [r for r in rows if (r["controller"], r["failure"]) == cell]
        n = len(rs)
        col = wilson(sum(r["collided"] for r in rs), n)
        goal = wilson(sum(r["reached_goal"] for r in rs), n)
        clear = [r["min_clearance"] for r in rs]
        laps = [[float(e) for e in r["lap_path_errors"].split(";")] for r in rs
                if r["lap_path_errors"]]
        lap_means = []
        for i in range(max((len(l) for l in laps), default=0)):
            vals = [l[i] for l in laps if len(l) > i]
            lap_means.append(f"{statistics.mean(vals):.3f}" + ("" if len(vals) == n
                                                                else f" ({len(vals)})"))
        lines.append(
            f"| {cell[0]} | {cell[1]} | {n} | {col[0]:.2f} [{col[1]:.2f}, {col[2]:.2f}] | "
            f"{goal[0]:.2f} [{goal[1]:.2f}, {goal[2]:.2f}] | {min(clear):.3f} / "
            f"{statistics.median(clear):.3f} | "
            f"{statistics.mean(r['mean_path_error'] for r in rs):.3f} | {' '.join(lap_means)} |")
    table = "\n".join(lines)
    print(table)
    if md:
        with open(md, "w") as f:
            f.write(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
