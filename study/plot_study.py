#!/usr/bin/env python3
"""Draws a study's plots (PNG and SVG) from its CSVs alone: runs.csv, summary.csv, evolution.csv.

usage: plot_study.py OUTPUT_DIR

Every plot separates what the study varies: one panel per number of vehicles N (and, for
studies of instance files, per group of files), with N and the number of seeds or files
in each panel's title. Alpha-based plots are drawn only for generated studies. What each
plot shows is also written to plots.json (titles, panels, series and their points), so
that the plots can be checked without reading images.
"""
import csv
import json
import math
import os
import sys

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
except ImportError:  # the study itself does not need the plots
    sys.exit(f"plot_study.py: matplotlib is missing for {sys.executable} (Debian: python3-matplotlib); no plots drawn")

LABELS = {
    "best-response": "NE of Algorithm 1 (best response)",
    "cooperative-local": "cooperative local search",
    "optimum": "social optimum W*",
    "potential-max": "potential maximiser",
    "enumerate": "best NE",
    "enumerate-worst": "worst NE",
    "random-order": "random-order play: its most likely end",
}
# Distinct markers and line styles: the optimum, the best NE and the potential maximiser
# coincide over much of the range, and each must stay visible.
STYLES = {
    "best-response": dict(marker="o", ls="-"),
    "cooperative-local": dict(marker="v", ls="-"),
    "optimum": dict(marker="D", ls=":", mfc="none", ms=6),
    "enumerate": dict(marker="s", ls="-.", mfc="none", ms=4),
    "potential-max": dict(marker="x", ls="--", ms=5),
    "enumerate-worst": dict(marker="^", ls="--"),
    "random-order": dict(marker="P", ls="-", ms=5),
}
ORDER = ["best-response", "cooperative-local", "optimum", "enumerate", "potential-max"]

DESCRIPTION = {}  # plot name -> what it shows (plots.json)


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def save(fig, out, name, info):
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=130)
    plt.close(fig)
    DESCRIPTION[name] = info


def number(cell):
    return float(cell) if cell not in ("", None) else math.nan


def label_of(solver):
    return LABELS.get(solver, solver)


def style_of(solver):
    return dict(STYLES.get(solver, dict(marker="o", ls="-")))


def panels(summary):
    """The values of N in the summary, ascending: one panel each."""
    return sorted({int(r["N"]) for r in summary})


def seeds_per_point(summary, n):
    rows = [int(r["rows"]) for r in summary if int(r["N"]) == n]
    return max(rows) if rows else 0


def series(summary, n, solver, figure):
    rows = [r for r in summary if r["solver"] == solver and int(r["N"]) == n and r["alpha"] != ""]
    rows.sort(key=lambda r: float(r["alpha"]))
    return ([float(r["alpha"]) for r in rows], [number(r[figure + "_mean"]) for r in rows],
            [number(r[figure + "_ci95"]) for r in rows])


def grid_of(count):
    fig, axes = plt.subplots(1, count, figsize=(5.6 * count, 4.4), squeeze=False, sharey=True)
    return fig, list(axes[0])


def alpha_figure(summary, out, name, figure, worst, ylabel):
    ns = panels(summary)
    fig, axes = grid_of(len(ns))
    info = {"panels": []}
    solvers = {r["solver"] for r in summary}
    for ax, n in zip(axes, ns):
        panel = {"title": "", "series": []}
        for solver in [s for s in ORDER if s in solvers] + sorted(solvers - set(ORDER)):
            x, y, ci = series(summary, n, solver, figure)
            if not x or all(math.isnan(v) for v in y):
                continue
            ax.errorbar(x, y, yerr=ci, capsize=2, label=label_of(solver), **style_of(solver))
            panel["series"].append({"label": label_of(solver), "x": x, "y": y})
            if solver == "enumerate" and worst:
                x, y, ci = series(summary, n, solver, worst)
                ax.errorbar(x, y, yerr=ci, capsize=2, label=LABELS["enumerate-worst"], **style_of("enumerate-worst"))
                panel["series"].append({"label": LABELS["enumerate-worst"], "x": x, "y": y})
        panel["title"] = f"N = {n}, {seeds_per_point(summary, n)} seeds per alpha"
        ax.set_title(panel["title"] + "\nmean, error bars: 95% CI of the mean", fontsize=9)
        ax.set_xlabel("alpha (s): preferred times U(0, alpha)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        info["panels"].append(panel)
    axes[0].set_ylabel(ylabel)
    save(fig, out, name, info)


def finish_panel(ax, info, panel, subtitle, xlabel="alpha (s): preferred times U(0, alpha)"):
    """A ratio panel's common end: the line at 1, its titles, grid and legend, and its entry in plots.json."""
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_title(panel["title"] + "\n" + subtitle, fontsize=9)
    ax.set_xlabel(xlabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    info["panels"].append(panel)


def prices(summary, out):
    if not any(r["solver"] == "enumerate" and r["poa_mean"] != "" for r in summary):
        return
    ns = panels(summary)
    fig, axes = grid_of(len(ns))
    info = {"panels": []}
    for ax, n in zip(axes, ns):
        panel = {"title": f"N = {n}, {seeds_per_point(summary, n)} seeds per alpha", "series": []}
        for figure, label, marker in (("poa", "price of anarchy  W* / min NE W", "o"),
                                      ("pos", "price of stability  W* / max NE W", "s")):
            x, y, ci = series(summary, n, "enumerate", figure)
            ax.errorbar(x, y, yerr=ci, marker=marker, ms=3, capsize=2, label=label)
            panel["series"].append({"label": label, "x": x, "y": y})
        finish_panel(ax, info, panel, "mean, error bars: 95% CI of the mean", "alpha (s)")
    axes[0].set_ylabel("ratio")
    save(fig, out, "poa_pos", info)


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
    info = {"panels": [{"title": f"{len(by_instance)} instances", "series": []}]}
    for s in solvers:
        r = sorted(ratios[s])
        if not r:
            continue
        finite = [x for x in r if math.isfinite(x)]
        taus = sorted(set(finite)) or [1.0]
        share = [sum(1 for x in r if x <= tau) / len(r) for tau in taus]
        ax.step(taus, share, where="post", label=s)
        info["panels"][0]["series"].append({"label": s, "x": taus, "y": share})
    ax.set_xscale("log")
    ax.set_title(f"performance profile over {len(by_instance)} instances (a limit counts as unsolved)", fontsize=9)
    ax.set_xlabel("tau (time / fastest solver's time on the instance)")
    ax.set_ylabel("share of instances solved within tau")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    save(fig, out, "performance_profile", info)


def runtimes(runs, out):
    """Seconds per solve as a distribution per solver (one box per N), limits marked."""
    solvers = []
    for r in runs:
        if r["solver"] not in solvers:
            solvers.append(r["solver"])
    ns = sorted({int(r["N"]) for r in runs})
    fig, ax = plt.subplots(figsize=(max(6.4, 1.2 * len(solvers) * len(ns)), 4.4))
    info = {"panels": [{"title": "", "series": []}]}
    positions, data, names = [], [], []
    for k, s in enumerate(solvers):
        for j, n in enumerate(ns):
            times = [max(number(r["seconds"]), 1e-7) for r in runs if r["solver"] == s and int(r["N"]) == n]
            stopped = [max(number(r["seconds"]), 1e-7) for r in runs
                       if r["solver"] == s and int(r["N"]) == n and r["status"] == "limit-reached"]
            if not times:
                continue
            at = k * (len(ns) + 1) + j
            positions.append(at)
            data.append(times)
            names.append(f"{s}\nN = {n}" if len(ns) > 1 else s)
            if stopped:
                ax.scatter([at] * len(stopped), stopped, marker="x", color="red", zorder=3,
                           label="stopped by a limit" if "stopped by a limit" not in ax.get_legend_handles_labels()[1]
                           else None)
            info["panels"][0]["series"].append({"label": s, "N": n, "solves": len(times), "stopped": len(stopped)})
    ax.boxplot(data, positions=positions, widths=0.6)
    ax.set_xticks(positions)
    ax.set_xticklabels(names, fontsize=7, rotation=20)
    ax.set_yscale("log")
    ax.set_ylabel("seconds per solve")
    info["panels"][0]["title"] = "time per solve, " + ", ".join(f"N = {n}" for n in ns)
    ax.set_title(info["panels"][0]["title"] + " (box: quartiles, whiskers 1.5 IQR)", fontsize=9)
    ax.grid(alpha=0.3, which="both", axis="y")
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=8)
    save(fig, out, "runtimes", info)


def per_instance_prices(runs, out):
    """Studies of instance files: PoA and PoS of each file (they have no alpha)."""
    rows = [r for r in runs if r["solver"] == "enumerate" and r.get("poa", "") != ""]
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(max(6.4, 0.35 * len(rows)), 4.4))
    names = [r["instance"] for r in rows]
    x = list(range(len(rows)))
    info = {"panels": [{"title": f"{len(rows)} instance files", "series": []}]}
    for figure, label, marker in (("poa", "price of anarchy", "o"), ("pos", "price of stability", "s")):
        y = [number(r[figure]) for r in rows]
        ax.plot(x, y, marker=marker, ls="none", label=label)
        info["panels"][0]["series"].append({"label": label, "x": names, "y": y})
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xticks(x)
    ax.set_xticklabels([f"{n}\n(N = {r['N']})" for n, r in zip(names, rows)], fontsize=6, rotation=60)
    ax.set_ylabel("ratio")
    ax.set_title(info["panels"][0]["title"], fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out, "per_instance_poa_pos", info)


def evolution(rows, out):
    if not rows:
        return
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    vehicles = []
    for r in rows:
        if r["vehicle"] not in vehicles:
            vehicles.append(r["vehicle"])
    steps = sorted({int(r["step"]) for r in rows})
    # Vehicles that share a departure would hide each other: each line is nudged by a small,
    # fixed fraction of the time range, and has its own marker and style.
    times = [float(r["departure"]) for r in rows]
    nudge = (max(times) - min(times) or 1.0) * 0.006
    markers = "osD^vP*X"
    styles = ["-", "--", "-.", ":"]
    info = {"panels": [{"title": "evolution of the strategy profile", "series": []}]}
    for k, v in enumerate(vehicles):
        pts = [(int(r["step"]), float(r["departure"])) for r in rows if r["vehicle"] == v]
        offset = (k - (len(vehicles) - 1) / 2) * nudge
        ax.step([p[0] for p in pts], [p[1] + offset for p in pts], where="post", marker=markers[k % len(markers)],
                ls=styles[k % len(styles)], ms=4, mfc="none", label=f"vehicle {v}")
        info["panels"][0]["series"].append({"label": f"vehicle {v}", "x": [p[0] for p in pts],
                                             "y": [p[1] for p in pts]})
    ax.set_xticks(steps)
    ax.set_xlabel("move of Algorithm 1 (0 = preferred times)")
    ax.set_ylabel("departure time (s)")
    name = rows[0].get("instance") or "the study's example"
    ax.set_title(f"evolution of the strategy profile: {name}\n(lines nudged apart where they coincide)", fontsize=9)
    info["panels"][0]["title"] = f"evolution of the strategy profile: {name}"
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, out, "evolution", info)


def fleets(rows, out):
    """Vehicle-level against fleet-level play against the number of owners k (fleets.csv)."""
    panels = [("poa", "price of anarchy", "vehicle_poa", "fleet_poa"),
              ("pos", "price of stability", "vehicle_pos", "fleet_pos"),
              ("brd_loss", "loss of the dynamics' NE, 1 - W / W*", "vehicle_brd_loss", "fleet_brd_loss"),
              ("fuel", "fuel saving of the dynamics' NE ($)", "vehicle_fuel_saving", "fleet_fuel_saving")]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.6 * len(panels), 4.0), squeeze=False)
    info = {"panels": []}
    for ax, (key, title, vehicle, fleet) in zip(axes[0], panels):
        panel = {"title": title, "series": []}
        for n in sorted({int(r["N"]) for r in rows}):
            sel = sorted((r for r in rows if int(r["N"]) == n), key=lambda r: int(r["fleets"]))
            x = [int(r["fleets"]) for r in sel]
            for column, label, style in ((vehicle, "trucks as players", dict(marker="o", ls="-")),
                                         (fleet, "fleets as players", dict(marker="s", ls="--"))):
                y = [number(r[column]) for r in sel]
                if all(math.isnan(v) for v in y):
                    continue
                ax.plot(x, y, label=f"{label}, N = {n}", **style)
                panel["series"].append({"label": f"{label}, N = {n}", "x": x, "y": y})
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("owners k (trucks split among them at random)")
        ax.set_xscale("log")
        ax.set_xticks(sorted({int(r["fleets"]) for r in rows}))
        ax.get_xaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.grid(alpha=0.3)
        if panel["series"]:
            ax.legend(fontsize=7)
        info["panels"].append(panel)
    save(fig, out, "fleets", info)


def prices_by_n(summary, out):
    """PoA and PoS against alpha, one line per N (the figure the paper could not draw)."""
    rows = [r for r in summary if r["solver"] == "enumerate" and r["alpha"] != "" and r["poa_mean"] != ""]
    ns = sorted({int(r["N"]) for r in rows})
    if len(ns) < 2:
        return
    stopped = {(int(r["N"]), float(r["alpha"])) for r in summary
               if r["solver"] == "enumerate" and r["alpha"] != "" and int(r["limit_reached"]) > 0}
    fig, axes = plt.subplots(1, 2, figsize=(11.2, 4.4), squeeze=False)
    info = {"panels": [], "left_out": sorted(stopped)}
    for ax, (figure, title) in zip(axes[0], (("poa", "price of anarchy  W* / min NE W"),
                                             ("pos", "price of stability  W* / max NE W"))):
        panel = {"title": title, "series": []}
        for n in ns:
            x, y, ci = series(summary, n, "enumerate", figure)
            # A mean over only the seeds that finished would be biased: such alphas are left out.
            points = [(a, b, c) for a, b, c in zip(x, y, ci) if not math.isnan(b) and (n, a) not in stopped]
            if not points:
                continue
            x, y, ci = zip(*points)
            label = f"N = {n} ({seeds_per_point(summary, n)} seeds per alpha)"
            ax.errorbar(x, y, yerr=ci, marker="o", ms=3, capsize=2, label=label)
            panel["series"].append({"label": label, "x": list(x), "y": list(y)})
        finish_panel(ax, info, panel, "mean, 95% CI; where a limit stopped a solve: left out")
    axes[0][0].set_ylabel("ratio")
    save(fig, out, "poa_pos_by_n", info)


def against_optimum(summary, out):
    """Each solver's mean W / W* against alpha, one panel per N, with its bootstrap interval."""
    if not any(r.get("w_over_wstar_mean", "") != "" for r in summary):
        return
    ns = panels(summary)
    fig, axes = grid_of(len(ns))
    info = {"panels": []}
    solvers = list(dict.fromkeys(r["solver"] for r in summary))
    for ax, n in zip(axes, ns):
        panel = {"title": f"N = {n}, {seeds_per_point(summary, n)} seeds per alpha", "series": []}
        for solver in solvers:
            rows = sorted((r for r in summary if r["solver"] == solver and int(r["N"]) == n and r["alpha"] != ""
                           and r["w_over_wstar_mean"] != ""), key=lambda r: float(r["alpha"]))
            if not rows:
                continue
            x = [float(r["alpha"]) for r in rows]
            y = [float(r["w_over_wstar_mean"]) for r in rows]
            low = [float(r["w_over_wstar_low"]) for r in rows]
            high = [float(r["w_over_wstar_high"]) for r in rows]
            ax.errorbar(x, y, yerr=[[m - lo for m, lo in zip(y, low)], [hi - m for m, hi in zip(y, high)]],
                        capsize=2, label=label_of(solver), **style_of(solver))
            panel["series"].append({"label": label_of(solver), "x": x, "y": y, "low": low, "high": high})
        finish_panel(ax, info, panel, "mean W / W*, error bars: 95% bootstrap interval")
    axes[0].set_ylabel("W / W* (1: the social optimum)")
    save(fig, out, "w_over_wstar", info)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    runs = read(os.path.join(out, "runs.csv"))
    summary = read(os.path.join(out, "summary.csv"))
    generated = any(r["alpha"] != "" for r in summary)
    fleet_path = os.path.join(out, "fleets.csv")
    if os.path.exists(fleet_path):
        # A study of owners: its alpha figures would mix the numbers of owners.
        fleets(read(fleet_path), out)
    elif generated:
        alpha_figure(summary, out, "fig4a_fuel_saving", "fuel_saving", "worst_fuel_saving",
                     "average total fuel saving ($)")
        alpha_figure(summary, out, "fig4b_non_platooning", "non_platooning_share", "worst_non_platooning_share",
                     "average share of non-platooning vehicles")
        prices(summary, out)
        prices_by_n(summary, out)
        against_optimum(summary, out)
    else:
        per_instance_prices(runs, out)
    performance_profile(runs, out)
    runtimes(runs, out)
    path = os.path.join(out, "evolution.csv")
    evolution(read(path) if os.path.exists(path) else [], out)
    with open(os.path.join(out, "plots.json"), "w") as f:
        json.dump(DESCRIPTION, f, indent=1)
    print(f"plot_study.py: plots written to {os.path.join(out, '')} (what each shows: plots.json)", file=sys.stderr)


if __name__ == "__main__":
    main()
