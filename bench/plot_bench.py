#!/usr/bin/env python3
"""Runtime against N on a log scale, per solver, from Google Benchmark's JSON output.

usage: plot_bench.py BENCH.json OUTPUT_STEM   (writes OUTPUT_STEM.png and .svg, and a table on stdout)
"""
import json
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_bench.py: matplotlib is missing (Debian: python3-matplotlib)")

UNIT = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    data = json.load(open(sys.argv[1]))
    series = {}
    for b in data["benchmarks"]:
        name = b.get("run_name", b["name"])
        if not name.startswith("BM_Solver/") or b.get("aggregate_name", "median") != "median" and "aggregate_name" in b:
            continue
        parts = name.split("/")
        solver, n = parts[1], int(parts[2])
        # A solve stopped by the limit measured the limit, not the solver: kept apart.
        stopped = b.get("limit_reached", 0) > 0
        series.setdefault(solver, {})[n] = (b["real_time"] * UNIT[b["time_unit"]], stopped)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ns = sorted({n for s in series.values() for n in s})
    print("| solver | " + " | ".join(f"N={n}" for n in ns) + " |")
    print("|---|" + "---|" * len(ns))
    limit_drawn = False
    for solver, by_n in sorted(series.items()):
        xs = [n for n in sorted(by_n) if not by_n[n][1]]
        line, = ax.plot(xs, [by_n[n][0] for n in xs], marker="o", label=solver)
        stopped = [n for n in sorted(by_n) if by_n[n][1]]
        if stopped:
            ax.scatter(stopped, [by_n[n][0] for n in stopped], marker="x", s=60, color=line.get_color(),
                       label=None if limit_drawn else "stopped by the 10 s limit (x)")
            limit_drawn = True

        def cell(n):
            if n not in by_n:
                return "–"
            seconds, stopped = by_n[n]
            return "limit" if stopped else f"{seconds:.3g} s"
        print(f"| {solver} | " + " | ".join(cell(n) for n in ns) + " |")
    ax.set_yscale("log")
    ax.set_xlabel("vehicles N (paper set-up, alpha = 1500)")
    ax.set_ylabel("seconds per solve")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{sys.argv[2]}.{ext}", dpi=130)


if __name__ == "__main__":
    main()
