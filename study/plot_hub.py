#!/usr/bin/env python3
"""What selfishness costs at a hub: PoA, PoS and the loss of Algorithm 1's outcome against
the number of trucks per day, from a study's runs.csv (e.g. bench/hub-day.json).

usage: plot_hub.py OUTPUT_DIR [--png FILE]

Per window width (a study of several widths gives each its group `window-W`, one panel
each) and number of trucks N: PoA from the `enumerate` rows whose count is exact and
whose W* is proven, PoS from those whose best NE and W* are proven (a stopped count may
have proven its best NE first; both are empty otherwise), and W* / W of `best-response`
where the `optimum` row of the same instance is proven. Where the count stopped, its
bounds (PoA >= `poa_at_least`, PoS <= `pos_at_most`) are drawn apart, as hollow points
with dashed lines, never mixed into the exact means; where W* is not proven, W / W of
Algorithm 1's NE is at least optimum's W and at most its bound over it, both drawn the
same way. Every instance is a point; the line joins the means. Prints the table it plots
(instances used of those run, per width and N), so that missing points are never silent.
"""
import csv
import json
import sys
from collections import defaultdict

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    matplotlib = None

SERIES = [  # name, marker, colour, exact (filled) or a bound (hollow)
    ("PoA (worst NE)", "^", "C0", True),
    ("PoS (best NE)", "s", "C1", True),
    ("W* / W of Algorithm 1's NE", "o", "C2", True),
    ("PoA at least (count stopped)", "^", "C0", False),
    ("PoS at most (count stopped)", "s", "C1", False),
    ("W* / W of Algorithm 1's NE at most (W* not proven)", "o", "C2", False),
    ("W* / W of Algorithm 1's NE at least (W* not proven)", "v", "C2", False),
]


def window_of(row, default):
    group = row.get("group", "")
    return float(group[len("window-"):]) if group.startswith("window-") else default


def main():
    csv.field_size_limit(sys.maxsize)  # a day of 10,000 trucks has departures cells of 180 kB
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out_dir = sys.argv[1]
    png = sys.argv[sys.argv.index("--png") + 1] if "--png" in sys.argv else out_dir + "/hub_day.png"
    with open(out_dir + "/runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    try:
        with open(out_dir + "/config.json") as f:
            width = json.load(f).get("window", 500)
        default = float(width if not isinstance(width, list) else width[0])
    except (OSError, ValueError):
        default = 500.0
    by_instance = defaultdict(dict)
    for r in rows:
        by_instance[r["instance"]][r["solver"]] = r
    # series[window][name][N] -> values
    series = defaultdict(lambda: {name: defaultdict(list) for name, *_ in SERIES})
    runs = defaultdict(int)
    for solvers in by_instance.values():
        any_row = next(iter(solvers.values()))
        n, w = int(any_row["N"]), window_of(any_row, default)
        runs[(w, n)] += 1
        s = series[w]
        en = solvers.get("enumerate")
        # A stopped count can still have proven the best NE: PoS exact, PoA a bound.
        if en and en["poa"]:
            s["PoA (worst NE)"][n].append(float(en["poa"]))
        elif en and en.get("poa_at_least"):
            s["PoA at least (count stopped)"][n].append(float(en["poa_at_least"]))
        if en and en["pos"]:
            s["PoS (best NE)"][n].append(float(en["pos"]))
        elif en and en.get("pos_at_most"):
            s["PoS at most (count stopped)"][n].append(float(en["pos_at_most"]))
        opt, brd = solvers.get("optimum"), solvers.get("best-response")
        if opt and brd and float(brd["welfare"]) > 0:
            if opt["status"] == "optimal":
                s["W* / W of Algorithm 1's NE"][n].append(float(opt["welfare"]) / float(brd["welfare"]))
            elif opt.get("bound"):
                s["W* / W of Algorithm 1's NE at most (W* not proven)"][n].append(
                    float(opt["bound"]) / float(brd["welfare"]))
                s["W* / W of Algorithm 1's NE at least (W* not proven)"][n].append(
                    float(opt["welfare"]) / float(brd["welfare"]))
    widths = sorted(series)
    print("window | N | instances | " + " | ".join(f"{name}: mean (instances)" for name, *_ in SERIES))
    for w in widths:
        for n in sorted(n for (ww, n) in runs if ww == w):
            cells = []
            for name, *_ in SERIES:
                v = series[w][name].get(n, [])
                cells.append(f"{sum(v) / len(v):.4f} ({len(v)})" if v else "- (0)")
            print(f"{w:g} | {n} | {runs[(w, n)]} | " + " | ".join(cells))
    if matplotlib is None:
        sys.exit(f"plot_hub.py: matplotlib is missing for {sys.executable} (Debian: python3-matplotlib); no plot drawn")
    fig, axes = plt.subplots(1, len(widths), figsize=(6.4 * len(widths), 4.4), squeeze=False, sharey=True)
    for ax, w in zip(axes[0], widths):
        for name, marker, colour, exact in SERIES:
            values = series[w][name]
            xs = sorted(n for n in values if values[n])
            if not xs:
                continue
            for n in xs:
                ax.scatter([n] * len(values[n]), values[n], marker=marker, s=12, alpha=0.4,
                           facecolors=colour if exact else "none", edgecolors=colour)
            ax.plot(xs, [sum(values[n]) / len(values[n]) for n in xs], marker=marker, label=name, color=colour,
                    fillstyle="full" if exact else "none", linestyle="-" if exact else "--")
        ax.set_xscale("log")
        ax.set_xlabel(f"trucks per day at the hub (t ~ U(0, 86400 s), window ±{w:g} s)")
        ax.axhline(1.0, color="grey", lw=0.5)
        ax.legend(fontsize=7)
    axes[0][0].set_ylabel("ratio to W*")
    fig.suptitle("What selfishness costs at a hub (points: instances; lines: means; hollow: bounds)")
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    print("wrote " + png)


if __name__ == "__main__":
    main()
