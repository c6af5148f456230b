#!/usr/bin/env python3
"""What selfishness costs at a hub: PoA, PoS and the loss of Algorithm 1's outcome against
the number of trucks per day, from a study's runs.csv (e.g. bench/hub-day.json).

usage: plot_hub.py OUTPUT_DIR [--png FILE]

Per number of trucks N: PoA and PoS from the `enumerate` rows whose count is exact and
whose W* is proven (PoA and PoS are empty otherwise), and W* / W of `best-response` where
the `optimum` row of the same instance is proven. Every instance is a point; the line
joins the means. Where the count stopped, its bounds (PoA >= `poa_at_least`, PoS <=
`pos_at_most`) are drawn apart, as hollow points with their own lines, never mixed into
the exact means. Prints the table it plots (instances used of those run, per N), so that
missing points are never silent.
"""
import csv
import math
import sys
from collections import defaultdict

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    matplotlib = None


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out_dir = sys.argv[1]
    png = sys.argv[sys.argv.index("--png") + 1] if "--png" in sys.argv else out_dir + "/hub_day.png"
    with open(out_dir + "/runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    by_instance = defaultdict(dict)
    for r in rows:
        by_instance[r["instance"]][r["solver"]] = r
    series = {"PoA (worst NE)": defaultdict(list), "PoS (best NE)": defaultdict(list),
              "W* / W of Algorithm 1's NE": defaultdict(list),
              "PoA at least (count stopped)": defaultdict(list),
              "PoS at most (count stopped)": defaultdict(list)}
    runs = defaultdict(int)
    for solvers in by_instance.values():
        any_row = next(iter(solvers.values()))
        n = int(any_row["N"])
        runs[n] += 1
        en = solvers.get("enumerate")
        if en and en["poa"] and en["pos"]:
            series["PoA (worst NE)"][n].append(float(en["poa"]))
            series["PoS (best NE)"][n].append(float(en["pos"]))
        elif en and en.get("poa_at_least") and en.get("pos_at_most"):
            series["PoA at least (count stopped)"][n].append(float(en["poa_at_least"]))
            series["PoS at most (count stopped)"][n].append(float(en["pos_at_most"]))
        opt, brd = solvers.get("optimum"), solvers.get("best-response")
        if opt and brd and opt["status"] == "optimal" and float(brd["welfare"]) > 0:
            series["W* / W of Algorithm 1's NE"][n].append(float(opt["welfare"]) / float(brd["welfare"]))
    sizes = sorted(runs)
    print("N | instances | " + " | ".join(f"{name}: mean (instances)" for name in series))
    for n in sizes:
        cells = []
        for values in series.values():
            v = values.get(n, [])
            cells.append(f"{sum(v) / len(v):.4f} ({len(v)})" if v else f"- (0)")
        print(f"{n} | {runs[n]} | " + " | ".join(cells))
    if matplotlib is None:
        sys.exit(f"plot_hub.py: matplotlib is missing for {sys.executable} (Debian: python3-matplotlib); no plot drawn")
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = [("^", "C0", "full"), ("s", "C1", "full"), ("o", "C2", "full"), ("^", "C0", "none"), ("s", "C1", "none")]
    for (name, values), (marker, colour, fill) in zip(series.items(), styles):
        xs = [n for n in sizes if values.get(n)]
        if not xs:
            continue
        face = colour if fill == "full" else "none"
        for n in xs:
            ax.scatter([n] * len(values[n]), values[n], marker=marker, s=12, alpha=0.4, facecolors=face,
                       edgecolors=colour)
        ax.plot(xs, [sum(values[n]) / len(values[n]) for n in xs], marker=marker, label=name, color=colour,
                fillstyle=fill, linestyle="-" if fill == "full" else "--")
    ax.set_xlabel("trucks per day at the hub (t ~ U(0, 86400 s), window ±500 s)")
    ax.set_ylabel("ratio to W*")
    ax.set_title("What selfishness costs at a hub (points: instances; lines: means)")
    ax.axhline(1.0, color="grey", lw=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    print("wrote " + png)


if __name__ == "__main__":
    main()
