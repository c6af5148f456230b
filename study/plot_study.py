#!/usr/bin/env python3
"""Draws a study's plots (PNG and SVG) from its CSVs alone: runs.csv, summary.csv, evolution.csv.

usage: plot_study.py OUTPUT_DIR
"""
import csv
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:  # the study itself does not need the plots
    sys.exit("plot_study.py: matplotlib is missing (Debian: python3-matplotlib); no plots drawn")

LABELS = {
    "best-response": "NE (best-response dynamics)",
    "cooperative-local": "cooperative local search",
    "optimum": "social optimum W*",
    "potential-max": "potential maximiser",
    "enumerate": "best NE",
    "enumerate-worst": "worst NE",
}


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def save(fig, out, name):
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=130)
    plt.close(fig)


def number(cell):
    return float(cell) if cell not in ("", None) else math.nan


def series(summary, solver, figure):
    rows = [r for r in summary if r["solver"] == solver and r["alpha"] != ""]
    rows.sort(key=lambda r: float(r["alpha"]))
    return ([float(r["alpha"]) for r in rows], [number(r[figure + "_mean"]) for r in rows],
            [number(r[figure + "_ci95"]) for r in rows])


def figure4(summary, out):
    solvers = sorted({r["solver"] for r in summary})
    for figure, worst, ylabel, name in (
            ("fuel_saving", "worst_fuel_saving", "average total fuel saving ($)", "fig4a_fuel_saving"),
            ("non_platooning_share", "worst_non_platooning_share", "average share of non-platooning vehicles",
             "fig4b_non_platooning")):
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for solver in ["best-response", "cooperative-local", "optimum", "enumerate", "potential-max"]:
            if solver not in solvers:
                continue
            x, y, ci = series(summary, solver, figure)
            if x:
                ax.errorbar(x, y, yerr=ci, marker="o", ms=3, capsize=2, label=LABELS[solver])
            if solver == "enumerate":
                x, y, ci = series(summary, solver, worst)
                ax.errorbar(x, y, yerr=ci, marker="s", ms=3, capsize=2, ls="--", label=LABELS["enumerate-worst"])
        ax.set_xlabel("alpha (s): preferred times U(0, alpha)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        save(fig, out, name)


def prices(summary, out):
    if not any(r["solver"] == "enumerate" for r in summary):
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for figure, label in (("poa", "price of anarchy  W* / min NE W"), ("pos", "price of stability  W* / max NE W")):
        x, y, ci = series(summary, "enumerate", figure)
        ax.errorbar(x, y, yerr=ci, marker="o", ms=3, capsize=2, label=label)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xlabel("alpha (s)")
    ax.set_ylabel("ratio (mean, 95% CI)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out, "poa_pos")


def performance_profile(runs, out):
    """Dolan-More: share of instances each solver solves within tau times the fastest."""
    by_instance = {}
    for r in runs:
        by_instance.setdefault(r["instance"], {})[r["solver"]] = (number(r["seconds"]), r["status"])
    solvers = sorted({r["solver"] for r in runs})
    ratios = {s: [] for s in solvers}
    for times in by_instance.values():
        solved = [t for t, status in times.values() if status != "limit-reached"]
        if not solved:
            continue
        best = max(min(solved), 1e-9)
        for s in solvers:
            t, status = times.get(s, (math.inf, "missing"))
            ratios[s].append(max(t, 1e-9) / best if status != "limit-reached" else math.inf)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for s in solvers:
        r = sorted(ratios[s])
        if not r:
            continue
        finite = [x for x in r if math.isfinite(x)]
        taus = sorted(set(finite)) or [1.0]
        share = [sum(1 for x in r if x <= tau) / len(r) for tau in taus]
        ax.step(taus, share, where="post", label=s)
    ax.set_xscale("log")
    ax.set_xlabel("tau (time / fastest solver's time on the instance)")
    ax.set_ylabel("share of instances solved within tau")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save(fig, out, "performance_profile")


def runtime_vs_n(runs, out):
    groups = {}
    for r in runs:
        groups.setdefault(r["solver"], {}).setdefault(int(r["N"]), []).append(number(r["seconds"]))
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for s, by_n in sorted(groups.items()):
        ns = sorted(by_n)
        med = [sorted(by_n[n])[len(by_n[n]) // 2] for n in ns]
        ax.plot(ns, med, marker="o", label=s)
    ax.set_yscale("log")
    ax.set_xlabel("vehicles N")
    ax.set_ylabel("median seconds per instance")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save(fig, out, "runtime_vs_n")


def evolution(rows, out):
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    vehicles = []
    for r in rows:
        if r["vehicle"] not in vehicles:
            vehicles.append(r["vehicle"])
    for v in vehicles:
        pts = [(int(r["step"]), float(r["departure"])) for r in rows if r["vehicle"] == v]
        ax.step([p[0] for p in pts], [p[1] for p in pts], where="post", marker="o", ms=3, label=f"vehicle {v}")
    ax.set_xlabel("move of Algorithm 1 (0 = preferred times)")
    ax.set_ylabel("departure time (s)")
    ax.set_title("evolution of the strategy profile")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out, "evolution")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    runs = read(os.path.join(out, "runs.csv"))
    summary = read(os.path.join(out, "summary.csv"))
    figure4(summary, out)
    prices(summary, out)
    performance_profile(runs, out)
    runtime_vs_n(runs, out)
    path = os.path.join(out, "evolution.csv")
    evolution(read(path) if os.path.exists(path) else [], out)
    print(f"plot_study.py: plots written to {out}/", file=sys.stderr)


if __name__ == "__main__":
    main()
