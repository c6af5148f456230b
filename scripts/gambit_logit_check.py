#!/usr/bin/env python3
"""Cross-checks `platoon solve --solver logit` against Gambit's gambit-logit (by hand: CI
has no Gambit). Exports the instance with `platoon export-nfg`, traces Gambit's branch with
the same lambdas, solves with platoon, and prints the largest difference of any
probability at each lambda (each of Gambit's points there against the nearest of
platoon's crossings) and both end profiles' most likely slots.

usage: gambit_logit_check.py INSTANCE.json LAMBDAS [--platoon BIN] [--gambit-logit BIN]
       [--engine path|ipopt]
LAMBDAS: comma-separated, as the solver's `lambdas` option.
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("instance")
    ap.add_argument("lambdas")
    ap.add_argument("--platoon", default="build/platoon")
    ap.add_argument("--gambit-logit", default="/opt/gambit-16.6.0/bin/gambit-logit")
    ap.add_argument("--engine", default="path")
    args = ap.parse_args()
    wanted = [float(x) for x in args.lambdas.split(",")]
    with tempfile.NamedTemporaryFile(suffix=".nfg") as nfg:
        subprocess.run([args.platoon, "export-nfg", args.instance, "--output", nfg.name], check=True)
        marks = [x for w in args.lambdas.split(",") for x in ("-l", w)]
        gambit = subprocess.run([args.gambit_logit, "-q", "-d", "12", *marks, nfg.name],
                                check=True, capture_output=True, text=True).stdout
        # The end point alone, timed: what the performance comparison measures.
        start = time.perf_counter()
        terminal = subprocess.run([args.gambit_logit, "-q", "-d", "12", "-e", nfg.name],
                                  check=True, capture_output=True, text=True).stdout
        gambit_seconds = time.perf_counter() - start
    start = time.perf_counter()
    timed = subprocess.run([args.platoon, "solve", args.instance, "--solver", "logit", "--option",
                            f"engine={args.engine}"], check=True, capture_output=True, text=True).stdout
    platoon_seconds = time.perf_counter() - start
    # The solver's own clock: the process's start (loading its shared libraries, some
    # 20 ms whatever the game) left out.
    solver_seconds = json.loads(timed)["stats"]["seconds"]
    solved = subprocess.run([args.platoon, "solve", args.instance, "--solver", "logit", "--option",
                             f"engine={args.engine}", "--option", f"lambdas={args.lambdas}"],
                            check=True, capture_output=True, text=True).stdout
    logit = json.loads(solved)["logit"]
    ids = list(logit["slots"].keys())
    ours = {}
    for p in logit["points"]:
        if p["requested"]:
            ours.setdefault(p["lambda"], []).append([q for v in ids for q in p["probabilities"][v]])
    theirs = {}
    last = [float(x) for x in terminal.strip().splitlines()[-1].split(",")[1:]]
    for line in gambit.splitlines():
        cells = line.strip().split(",")
        if len(cells) < 2 or cells[0] == "NE":
            continue
        lam, probs = float(cells[0]), [float(x) for x in cells[1:]]
        for w in wanted:
            if abs(lam - w) <= 1e-9 * max(1.0, w):
                theirs.setdefault(w, []).append(probs)
    worst = 0.0
    for w in wanted:
        a, b = ours.get(w, []), theirs.get(w, [])
        if not a or not b:
            print(f"lambda {w}: platoon {len(a)} point(s), Gambit {len(b)}")
            continue
        # Gambit solves a requested lambda accurately once; platoon every time the branch
        # crosses it: each of Gambit's points against the nearest of platoon's.
        d = max(min(max(abs(x - y) for x, y in zip(pa, pb)) for pa in a) for pb in b)
        worst = max(worst, d)
        print(f"lambda {w}: {len(a)} crossing(s) in platoon, {len(b)} point(s) in Gambit, largest difference {d:.2e}")
    end = [q for v in ids for q in logit["points"][-1]["probabilities"][v]]
    sizes = [len(logit["slots"][v]) for v in ids]

    def argmax(p):
        out, k = [], 0
        for s in sizes:
            block = p[k:k + s]
            out.append(block.index(max(block)))
            k += s
        return out
    print(f"end: platoon {argmax(end)}, Gambit {argmax(last)}: {'same' if argmax(end) == argmax(last) else 'DIFFERENT'}")
    print(f"largest difference {worst:.2e}; end point alone, wall: gambit-logit -e {gambit_seconds:.3f} s, "
          f"platoon {platoon_seconds:.3f} s (ratio {gambit_seconds / platoon_seconds:.1f}); "
          f"platoon's solver {solver_seconds:.4f} s (ratio {gambit_seconds / solver_seconds:.0f})")


if __name__ == "__main__":
    sys.exit(main())
