#!/usr/bin/env python3
"""Cross-checks `platoon solve --solver enumerate` against Gambit's gambit-enumpure (by
hand: CI has no Gambit). For each instance, exports it with `platoon export-nfg
--rational` (payoffs as exact fractions of the file's decimals, which Gambit compares
exactly), lists Gambit's pure NE and platoon's, and prints whether the two sets agree.
Without instances, generates the paper's set-up over a few sizes and seeds 1-10.

usage: gambit_enumpure_check.py [INSTANCE.json ...] [--platoon BIN] [--gambit-enumpure BIN]
       [--decimal]   (export the doubles' decimals instead, to compare)
       [--exact]     (platoon's enumerate with --arithmetic exact: no tolerance)
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile


def strategies(nfg):
    """Each player's strategy labels (departure times, s) from the .nfg's second line."""
    line = nfg.split("\n")[1].strip()[1:-1]
    groups = [g.strip().lstrip("{") for g in line.split("}") if g.strip()]
    return [[float(x.strip('"')) for x in g.split()] for g in groups]


def gambit_equilibria(nfg, binary):
    out = subprocess.run([binary, "-q"], input=nfg, capture_output=True, text=True, check=True).stdout
    slots = strategies(nfg)
    found = set()
    for line in out.splitlines():
        if not line.startswith("NE,"):
            continue
        probabilities = [float(x) for x in line.split(",")[1:]]
        profile, k = [], 0
        for s in slots:
            profile.append(s[probabilities[k:k + len(s)].index(1.0)])
            k += len(s)
        found.add(tuple(profile))
    return found


def platoon_equilibria(instance, binary, exact):
    ids = [v["id"] for v in json.load(open(instance))["vehicles"]]
    command = [binary, "solve", instance, "--solver", "enumerate"] + (["--arithmetic", "exact"] if exact else [])
    r = json.loads(subprocess.run(command, capture_output=True, text=True, check=True).stdout)
    if not r["equilibria_listed"] or len(r["equilibria"]) != r["equilibrium_count"]:
        sys.exit(f"{instance}: not every NE was listed; raise --max-listed")
    return {tuple(e["departures"][i] for i in ids) for e in r["equilibria"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("instances", nargs="*")
    ap.add_argument("--platoon", default="build/platoon")
    ap.add_argument("--gambit-enumpure", default="/opt/gambit-16.6.0/bin/gambit-enumpure")
    ap.add_argument("--decimal", action="store_true")
    ap.add_argument("--exact", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as work:
        instances = args.instances
        if not instances:
            for vehicles, alpha in [(4, 300), (5, 300), (5, 600), (6, 600), (4, 1500), (6, 150)]:
                for seed in range(1, 11):
                    path = os.path.join(work, f"paper-n{vehicles}-a{alpha}-s{seed}.json")
                    with open(path, "w") as f:
                        subprocess.run([args.platoon, "generate", "--network", "paper", "--vehicles", str(vehicles),
                                        "--alpha", str(alpha), "--seed", str(seed)], stdout=f, check=True)
                    instances.append(path)
        same, equilibria = 0, 0
        for instance in instances:
            command = [args.platoon, "export-nfg", instance] + ([] if args.decimal else ["--rational"])
            nfg = subprocess.run(command, capture_output=True, text=True, check=True).stdout
            theirs, ours = gambit_equilibria(nfg, args.gambit_enumpure), platoon_equilibria(instance, args.platoon, args.exact)
            equilibria += len(ours)
            if theirs == ours:
                same += 1
            else:
                print(f"{os.path.basename(instance)}: platoon {len(ours)} NE, Gambit {len(theirs)}; "
                      f"only one of them: {sorted(ours ^ theirs)[:3]}")
        print(f"{same} of {len(instances)} games: the same NE set ({equilibria} NE in platoon's)")


if __name__ == "__main__":
    main()
