#!/usr/bin/python3
"""Fit time of dtmr's CART against scikit-learn on the same data, in one run.

Writes synthetic monitor samples (four failure signatures scaled by the controller, Gaussian
noise) at 10k, 100k and 1M rows as CSV, times scikit-learn's DecisionTreeClassifier (defaults:
gini, unpruned; controller as an ordinal column, i.e. the same 4 columns) with time.process_time
and wall time, then runs trees_benchmark's BM_Fit on the same CSV files (DTMR_TREES_BENCH_DATA)
and prints a Markdown table of medians and ratios.

  /usr/bin/python3 benchmarks/trees/compare_with_sklearn.py build/benchmarks/trees/trees_benchmark
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from sklearn.tree import DecisionTreeClassifier

SIZES = (10000, 100000, 1000000)
REPS = 3
LABELS = np.array(["gps", "left_motor", "nominal", "right_motor"])
CONTROLLERS = np.array(["mpc_a", "mpc_b", "mpc_c"])


def data(n, rng):
    c = rng.integers(0, 3, n)
    y = rng.integers(0, 4, n)
    off = np.array([[-0.2, 0.4, 0.0], [0.3, 0.1, 0.2], [0.0, 0.0, 0.0], [0.3, -0.1, -0.2]])
    x = off[y] * np.array([1.0, 1.5, 0.7])[c][:, None] + rng.normal(0, 0.12, (n, 3))
    x[:, 2] = np.remainder(x[:, 2] + np.pi, 2 * np.pi) - np.pi
    x[x[:, 2] <= -np.pi, 2] += 2 * np.pi
    return x, c, y


def main():
    bench = sys.argv[1]
    rng = np.random.default_rng(1)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        sk = {}
        for n in SIZES:
            x, c, y = data(n, rng)
            with open(os.path.join(tmp, f"fit_{n}.csv"), "w") as f:
                f.write("dx,dy,dtheta,controller,failure\n")
                for i in range(n):
                    f.write("%r,%r,%r,%s,%s\n" % (float(x[i, 0]), float(x[i, 1]), float(x[i, 2]),
                                                 CONTROLLERS[c[i]], LABELS[y[i]]))
            xs = np.column_stack([x, c.astype(float)])
            cpu, wall, leaves = [], [], 0
            for _ in range(REPS):
                clf = DecisionTreeClassifier(random_state=0)
                t0, w0 = time.process_time(), time.perf_counter()
                clf.fit(xs, LABELS[y])
                cpu.append(time.process_time() - t0)
                wall.append(time.perf_counter() - w0)
                leaves = clf.get_n_leaves()
            sk[n] = (statistics.median(cpu), statistics.median(wall), leaves)
            print(f"sklearn n={n}: cpu {sk[n][0]:.3f} s wall {sk[n][1]:.3f} s, {leaves} leaves",
                  flush=True)
        env = dict(os.environ, DTMR_TREES_BENCH_DATA=tmp)
        out = subprocess.run([bench, "--benchmark_filter=BM_Fit", "--benchmark_format=json"],
                             env=env, check=True, capture_output=True, text=True).stdout
        results = json.loads(out)["benchmarks"]
        for n in SIZES:
            runs = [b for b in results
                    if b["name"].startswith(f"BM_Fit/{n}/") and b.get("run_type") == "iteration"]
            cpu = statistics.median(b["cpu_time"] for b in runs) / 1e3  # ms -> s
            wall = statistics.median(b["real_time"] for b in runs) / 1e3
            leaves = int(runs[0]["leaves"])
            rows.append((n, cpu, wall, leaves, *sk[n]))
    print()
    print("| rows | dtmr cpu [s] | sklearn cpu [s] | sklearn / dtmr (cpu) | dtmr wall [s] | "
          "sklearn wall [s] | leaves dtmr / sklearn |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for n, cpu, wall, leaves, scpu, swall, sleaves in rows:
        print(f"| {n} | {cpu:.3f} | {scpu:.3f} | {scpu / cpu:.1f}x | {wall:.3f} | {swall:.3f} | "
              f"{leaves} / {sleaves} |")


if __name__ == "__main__":
    main()
