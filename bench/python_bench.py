#!/usr/bin/python3
"""The Python module's goals, measured (`make bench-python`; figures in the manual).

  calls      10,000 best-response solves of instances/paper-n10-a600-s3.json from Python
             against the same number of `platoon solve` calls (--command-calls to change).
  fixed      the fixed cost of one call: wall time per solve minus the solver's own time.
  enumerate  `enumerate` on the paper's 1,600 draws at N = 10 from Python against the same
             solves in Google Benchmark (BM_EnumeratePaperStudy), medians of 5.
  study      a Python loop over the 1,600 draws x enumerate, potential-max, optimum against
             `platoon study` on the same work, one thread each, medians of 3.

Run with Debian's interpreter and the build's module: `PYTHONPATH=build/python
/usr/bin/python3 bench/python_bench.py --build build [SECTIONS]`.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import platoon

ROOT = Path(__file__).resolve().parents[1]
PAPER10 = ROOT / "instances" / "paper-n10-a600-s3.json"
EXACT = ["enumerate", "potential-max", "optimum"]


def paper_draws():
    return [(alpha, seed) for alpha in range(0, 1501, 100) for seed in range(1, 101)]


def section_calls(build, args):
    game = platoon.load(PAPER10)
    start = time.perf_counter()
    for _ in range(10_000):
        platoon.solve(game, "best-response")
    python = time.perf_counter() - start
    command = [str(build / "platoon"), "solve", str(PAPER10), "--solver", "best-response"]
    start = time.perf_counter()
    for _ in range(args.command_calls):
        subprocess.run(command, stdout=subprocess.DEVNULL, check=True)
    per_command = (time.perf_counter() - start) / args.command_calls
    print(f"calls: 10,000 Python solves {python:.3f} s ({python / 1e4 * 1e6:.1f} us each); "
          f"{args.command_calls} command calls {per_command * args.command_calls:.2f} s "
          f"({per_command * 1e3:.2f} ms each, 10,000 would take {per_command * 1e4:.1f} s); "
          f"ratio {per_command * 1e4 / python:.0f}x")


def section_fixed(build, args):
    game = platoon.load(PAPER10)
    walls, solves = [], []
    for _ in range(10_000):
        start = time.perf_counter()
        result = platoon.solve(game, "best-response")
        walls.append(time.perf_counter() - start)
        solves.append(result.stats["seconds"])
    wall, solve = statistics.median(walls), statistics.median(solves)
    # The same call on a solver-free path: an option check that fails before any thread starts.
    refused = []
    for _ in range(10_000):
        start = time.perf_counter()
        try:
            platoon.solve(game, "best-response", time_limit=-1)
        except platoon.InvalidInput:
            pass
        refused.append(time.perf_counter() - start)
    print(f"fixed: median call {wall * 1e6:.1f} us, of which the solve {solve * 1e6:.1f} us: "
          f"fixed cost {(wall - solve) * 1e6:.1f} us; a refused call (no solve, no thread) "
          f"{statistics.median(refused) * 1e6:.1f} us")


def section_enumerate(build, args):
    games = [platoon.generate(10, alpha, seed=seed) for alpha, seed in paper_draws()]
    times = []
    for _ in range(5):
        start = time.perf_counter()
        for game in games:
            if platoon.solve(game, "enumerate").status != "optimal":
                raise SystemExit("not solved")
        times.append(time.perf_counter() - start)
    done = subprocess.run([str(build / "bench" / "platoon_bench"), "--benchmark_filter=BM_EnumeratePaperStudy/",
                           "--benchmark_format=json"], capture_output=True, text=True, check=True)
    report = json.loads(done.stdout)
    median = next(b for b in report["benchmarks"] if b["name"].endswith("_median"))
    cpp = median["real_time"]
    py = statistics.median(times)
    print(f"enumerate: 1,600 solves from Python {py:.3f} s (median of 5: "
          f"{', '.join(f'{t:.3f}' for t in times)}); Google Benchmark {cpp:.3f} s (median of 5); "
          f"Python / C++ = {py / cpp:.3f}")


def section_study(build, args):
    loops, studies = [], []
    config = {"format": "platoon-study/1", "name": "exact-three", "vehicles": [10], "seeds": 100,
              "solvers": [{"solver": s} for s in EXACT], "example": {"vehicles": 0}}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "config.json"
        path.write_text(json.dumps(config))
        for k in range(3):
            start = time.perf_counter()
            for alpha, seed in paper_draws():
                game = platoon.generate(10, alpha, seed=seed)
                for name in EXACT:
                    platoon.solve(game, name, time_limit=60)
            loops.append(time.perf_counter() - start)
            out = Path(tmp) / f"out{k}"
            start = time.perf_counter()
            subprocess.run([str(build / "platoon"), "study", str(path), "--threads", "1", "--no-plots", "--output",
                            str(out)], check=True, stderr=subprocess.DEVNULL)
            studies.append(time.perf_counter() - start)
    py, cli = statistics.median(loops), statistics.median(studies)
    print(f"study: Python loop {py:.2f} s ({', '.join(f'{t:.2f}' for t in loops)}); `platoon study --threads 1` "
          f"{cli:.2f} s ({', '.join(f'{t:.2f}' for t in studies)}); ratio {py / cli:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sections", nargs="*", default=["calls", "fixed", "enumerate", "study"])
    parser.add_argument("--build", default=str(ROOT / "build"), help="the build directory")
    parser.add_argument("--command-calls", type=int, default=10_000, help="platoon solve calls to time")
    args = parser.parse_args()
    build = Path(args.build).resolve()
    print(f"python {sys.version.split()[0]} ({sys.executable}), platoon module {platoon.__file__}")
    for name in args.sections:
        globals()[f"section_{name}"](build, args)


if __name__ == "__main__":
    main()
