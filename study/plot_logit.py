#!/usr/bin/env python3
"""The logit branch of a `platoon solve --solver logit` solution as a CSV and a plot.

usage: plot_logit.py SOLUTION.json [--csv BRANCH.csv] [--png BRANCH.png] [--title TEXT]

BRANCH.csv: one row per point of the branch and slot of a vehicle (long format):
subgame, point, lambda, requested, expected_welfare, expected_potential, regret, residual,
vehicle, slot (departure time, s), probability. When the game's independent sub-games
were traced one by one (the solution's logit.subgames), the rows are theirs: subgame is
its index and the figures are the sub-game's own; otherwise subgame is empty. Points
listed without probabilities (large branches list them only at requested lambdas and at
the end) give one row with the vehicle columns empty.
BRANCH.png: each vehicle's probability of its final slot (the solution's departure)
against lambda (log scale), in path order (its sub-game's path): where the branch turns
back the lines fold.
"""
import argparse
import csv
import json
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("solution")
    parser.add_argument("--csv")
    parser.add_argument("--png")
    parser.add_argument("--title", default="")
    args = parser.parse_args()
    try:
        with open(args.solution) as f:
            solution = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        sys.exit(f"plot_logit.py: {args.solution}: {e}")
    logit = solution.get("logit")
    if not isinstance(logit, dict) or "points" not in logit or "slots" not in logit:
        sys.exit(f"plot_logit.py: {args.solution}: no logit branch (solve with --solver logit)")
    slots = logit["slots"]
    # (subgame index or "", its points): the whole branch, or each sub-game's.
    branches = [(c, part["points"]) for c, part in enumerate(logit["subgames"])] \
        if logit.get("subgames") else [("", logit["points"])]

    if args.csv:
        with open(args.csv, "w", newline="") as f:
            out = csv.writer(f)
            out.writerow(["subgame", "point", "lambda", "requested", "expected_welfare", "expected_potential",
                          "regret", "residual", "vehicle", "slot", "probability"])
            for subgame, points in branches:
                for k, p in enumerate(points):
                    head = [subgame, k, repr(p["lambda"]), int(p["requested"]), repr(p["expected_welfare"]),
                            repr(p["expected_potential"]), repr(p["regret"]), repr(p["residual"])]
                    if "probabilities" not in p:
                        out.writerow(head + ["", "", ""])
                        continue
                    for vehicle, probabilities in p["probabilities"].items():
                        for t, q in zip(slots[vehicle], probabilities):
                            out.writerow(head + [vehicle, repr(t), repr(q)])

    if args.png:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            sys.exit(f"plot_logit.py: matplotlib is missing for {sys.executable} (Debian: python3-matplotlib)")
        departures = solution.get("departures", {})
        fig, ax = plt.subplots(figsize=(8, 5))
        for _, points in branches:
            listed = [p for p in points if "probabilities" in p and p["lambda"] > 0]
            for vehicle in (listed[0]["probabilities"] if listed else {}):
                times = slots[vehicle]
                final = departures.get(vehicle)
                if final is None or final not in times:
                    continue
                a = times.index(final)
                ax.plot([p["lambda"] for p in listed], [p["probabilities"][vehicle][a] for p in listed],
                        linewidth=1, label=vehicle)
        ax.set_xscale("log")
        ax.set_xlabel("lambda (1/$)")
        ax.set_ylabel("probability of the final slot")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(args.title or f"logit branch ({logit.get('engine', '')})")
        if len(slots) <= 12:
            ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(args.png, dpi=110)


if __name__ == "__main__":
    main()
