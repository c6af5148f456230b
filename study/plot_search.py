#!/usr/bin/env python3
"""Draws the plots of `platoon search-worst --output DIR` from its CSVs alone.

usage: plot_search.py OUTPUT_DIR

runs.csv -> search.png: for each objective, the worst loss found against N, by the best
NLopt algorithm (solid) and by uniform random sampling of the same box with the same
budget (dashed).
progress.csv -> progress.png: for each objective at the largest N, the best loss so far
against evaluations, one line per algorithm.
"""
import csv
import os
import sys
from collections import defaultdict

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(f"plot_search.py: matplotlib is missing for {sys.executable} (Debian: python3-matplotlib); no plots drawn")


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def worst_against_n(out, rows):
    objectives = list(dict.fromkeys(r["objective"] for r in rows))
    fig, axes = plt.subplots(1, len(objectives), figsize=(4 * len(objectives), 3.6), squeeze=False)
    for ax, objective in zip(axes[0], objectives):
        best = defaultdict(lambda: None)
        random = {}
        for r in rows:
            if r["objective"] != objective or r["found"] != "true":
                continue
            n, value = int(r["N"]), float(r["best"])
            if r["algorithm"] == "random":
                random[n] = value
            elif best[n] is None or value > best[n]:
                best[n] = value
        ns = sorted(n for n in best if best[n] is not None)
        ax.plot(ns, [best[n] for n in ns], "o-", label="best NLopt algorithm")
        rs = sorted(random)
        if rs:
            ax.plot(rs, [random[n] for n in rs], "s--", label="random sampling")
        ax.set_title(objective)
        ax.set_xlabel("trucks N")
        ax.set_ylabel("worst loss found")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "search.png"), dpi=120)
    plt.close(fig)


def progress_lines(out, rows):
    if not rows:
        return
    objectives = list(dict.fromkeys(r["objective"] for r in rows))
    n_max = max(int(r["N"]) for r in rows)
    fig, axes = plt.subplots(1, len(objectives), figsize=(4 * len(objectives), 3.6), squeeze=False)
    for ax, objective in zip(axes[0], objectives):
        lines = defaultdict(list)
        for r in rows:
            if r["objective"] == objective and int(r["N"]) == n_max:
                lines[r["algorithm"]].append((int(r["evaluation"]), float(r["best"])))
        for algorithm, points in lines.items():
            xs, ys = zip(*points)
            ax.step(xs, ys, where="post", label=algorithm)
        ax.set_xscale("log")
        ax.set_title(f"{objective}, N = {n_max}")
        ax.set_xlabel("evaluations")
        ax.set_ylabel("best loss so far")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "progress.png"), dpi=120)
    plt.close(fig)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_search.py OUTPUT_DIR")
    out = sys.argv[1]
    worst_against_n(out, read(os.path.join(out, "runs.csv")))
    progress_lines(out, read(os.path.join(out, "progress.csv")))


if __name__ == "__main__":
    main()
