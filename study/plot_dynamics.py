#!/usr/bin/env python3
"""Draws the plots of `platoon analyze dynamics --output DIR` from its CSVs alone.

usage: plot_dynamics.py OUTPUT_DIR

end_points.csv -> end_points.png: the probability of each end point of random-order play,
most likely first, each bar labelled with its welfare W; potential maximisers hatched.
logit.csv -> logit.png: the expected steps until the chain first reaches a potential
maximiser against beta (log scale), and the welfare under the stationary distribution
against beta.
"""
import csv
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit(f"plot_dynamics.py: matplotlib is missing for {sys.executable} (Debian: python3-matplotlib); no plots drawn")


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def end_points(out, rows):
    rows = rows[:40]  # the rest are too small to see
    fig, ax = plt.subplots(figsize=(max(5, 0.45 * len(rows) + 2), 4))
    xs = range(len(rows))
    bars = ax.bar(xs, [float(r["probability"]) for r in rows], color="tab:blue")
    for bar, r in zip(bars, rows):
        if r["potential_max"] == "true":
            bar.set_hatch("//")
            bar.set_edgecolor("black")
        ax.annotate(f"{float(r['welfare']):.2f}", (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center", va="bottom", fontsize=7)
    ax.set_xticks(list(xs), [r["rank"] for r in rows])
    ax.set_xlabel("end point (pure NE), most likely first; label: its welfare W ($)")
    ax.set_ylabel("probability")
    ax.set_title("Where random-order play ends (hatched: potential maximiser)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "end_points.png"), dpi=120)


def series(rows, column):
    """(beta, value) of the rows whose cell is not empty: an empty cell is a solve whose
    figures could not be trusted (see dynamics.json's reasons)."""
    points = [(float(r["beta"]), float(r[column])) for r in rows if r[column] != ""]
    return [p[0] for p in points], [p[1] for p in points]


def logit(out, rows):
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    left.plot(*series(rows, "hitting_time"), marker="o")
    left.set_yscale("log")
    left.set_xlabel("beta (1/$)")
    left.set_ylabel("expected steps to a potential maximiser")
    right.plot(*series(rows, "expected_welfare"), marker="s", color="tab:green")
    right.set_xlabel("beta (1/$)")
    right.set_ylabel("expected W under the stationary distribution ($)")
    fig.suptitle("Logit-response dynamics")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "logit.png"), dpi=120)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    drawn = False
    for name, draw in (("end_points.csv", end_points), ("logit.csv", logit)):
        path = os.path.join(out, name)
        if os.path.exists(path):
            rows = read(path)
            if rows:
                draw(out, rows)
                drawn = True
    if not drawn:
        sys.exit(f"plot_dynamics.py: nothing to plot in {out}")


if __name__ == "__main__":
    main()
