#!/usr/bin/python3
"""Plots coverage_study's CSV: coverage of the true label against mean plausible-set size.

  /usr/bin/python3 benchmarks/trees/plot_coverage.py coverage.csv coverage.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    src, dst = sys.argv[1], sys.argv[2]
    series = {}
    with open(src) as f:
        for row in csv.DictReader(f):
            series.setdefault(row["scheme"], []).append(
                (float(row["mean_set_size"]), float(row["coverage"]), row["parameter"]))
    fig, ax = plt.subplots(figsize=(7, 5))
    style = {"boundary-l2": "o-", "knn-l2": "s-", "boundary-linf": "o--", "knn-linf": "s--"}
    for name, pts in sorted(series.items()):
        pts.sort()
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style.get(name, ".-"), label=name)
        for x, y, prm in pts[::2]:
            ax.annotate(prm, (x, y), textcoords="offset points", xytext=(4, -10), fontsize=7)
    ax.set_xlabel("mean plausible-set size [labels]")
    ax.set_ylabel("coverage of the true label")
    ax.set_title("Plausible sets on held-out noisy samples\n(boundary: radius r; kNN: N_s)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(dst, dpi=120)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main()
