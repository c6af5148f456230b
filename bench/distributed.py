#!/usr/bin/env python3
"""Studies past one process: speed-up over MPI ranks, load balance, and a cluster estimate.

A benchmark (the tables of docs/guide/clusters.md), not a test: wall times on a
shared machine vary, so every variant runs REPEATS times, interleaved, and medians are
quoted.

    python3 bench/distributed.py [BUILD] [--repeats 3] [--estimate]

1. The paper's default study (1,600 instances x 5 solvers): one process with one thread,
   `mpirun -np 1`, `mpirun -np 2` (one thread per rank: Open MPI binds each rank to a
   core), and one process with two threads for reference.
2. Load balance on bench/mixed-cost.json, whose instances' solve times differ by four
   orders of magnitude: the busiest rank's share of the solve time under `mpirun -np 2`,
   of two shards (`--shard I/2`, split by estimated cost), and of two splits by count
   (halves, round robin) of the same measured times.
3. With --estimate: bench/n20-exact.json (N = 20, 16 alphas x 3 seeds, the three exact
   solvers; ~13 minutes on one core) and the wall time of 10,000 seeds on 64 cores.
"""
import csv
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
args = [a for a in sys.argv[1:] if not a.startswith("--")]
BUILD = args[0] if args else "build"
PLATOON = os.path.join(ROOT, BUILD, "platoon") if not os.path.isabs(BUILD) else os.path.join(BUILD, "platoon")
REPEATS = 3
if "--repeats" in sys.argv:
    REPEATS = int(sys.argv[sys.argv.index("--repeats") + 1])
MPI_ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
WORK = tempfile.mkdtemp(prefix="platoon-distributed-")


def run(command, out_dir):
    shutil.rmtree(out_dir, ignore_errors=True)
    start = time.monotonic()
    done = subprocess.run(command + ["--no-plots", "--output", out_dir], env=MPI_ENV, capture_output=True, text=True)
    wall = time.monotonic() - start
    if done.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(command), done.stderr))
    return wall, done.stderr


def per_instance_seconds(runs_csv):
    totals = {}
    with open(runs_csv) as f:
        for row in csv.DictReader(f):
            totals[row["instance"]] = totals.get(row["instance"], 0.0) + float(row["seconds"])
    return totals  # in the study's instance order (dicts keep insertion order)


def one_thread(config_name, out_dir):
    """A bench config studied by one process on one thread: wall seconds, per-instance solve seconds."""
    wall, _ = run([PLATOON, "study", os.path.join(ROOT, "bench", config_name), "--threads", "1"], out_dir)
    return wall, list(per_instance_seconds(os.path.join(out_dir, "runs.csv")).values())


def busiest_share(loads):
    return max(loads) / sum(loads)


def speedup():
    variants = [
        ("one process, 1 thread", [PLATOON, "study", "--threads", "1"]),
        ("mpirun -np 1", ["mpirun", "-np", "1", PLATOON, "study"]),
        ("mpirun -np 2 (1 thread per rank)", ["mpirun", "-np", "2", PLATOON, "study"]),
        ("one process, 2 threads", [PLATOON, "study", "--threads", "2"]),
    ]
    walls = {label: [] for label, _ in variants}
    for _ in range(REPEATS):
        for label, command in variants:
            walls[label].append(run(command, os.path.join(WORK, "paper"))[0])
    base = statistics.median(walls[variants[0][0]])
    print("| the paper's study (8,000 rows) | median wall s (of %d) | runs | speed-up vs 1 thread |" % REPEATS)
    print("|---|---|---|---|")
    for label, _ in variants:
        m = statistics.median(walls[label])
        print("| %s | %.2f | %s | %.2f× |" % (label, m, ", ".join("%.2f" % w for w in walls[label]), base / m))
    print()


def balance():
    config = os.path.join(ROOT, "bench", "mixed-cost.json")
    wall1, times = one_thread("mixed-cost.json", os.path.join(WORK, "mixed-1"))
    print("Instances: %d; solve time per instance %.2g s to %.2g s (ratio %.0f×); one thread: %.2f s wall."
          % (len(times), min(times), max(times), max(times) / min(times), wall1))
    print()
    print("| split of bench/mixed-cost.json over 2 | busiest share of solve time (ideal 0.5) | wall s |")
    print("|---|---|---|")
    shares, walls = [], []
    for _ in range(REPEATS):
        wall, err = run(["mpirun", "-np", "2", PLATOON, "study", config], os.path.join(WORK, "mixed-mpi"))
        shares.append(float(re.search(r"busiest rank's share ([0-9.]+)", err).group(1)))
        walls.append(wall)
    print("| mpirun -np 2 (dynamic, dearest first), median of %d | %.3f | %.2f |"
          % (REPEATS, statistics.median(shares), statistics.median(walls)))
    loads, shard_walls = [], []
    for k in (1, 2):
        wall, _ = run([PLATOON, "study", config, "--threads", "1", "--shard", "%d/2" % k],
                      os.path.join(WORK, "mixed-shard%d" % k))
        loads.append(sum(per_instance_seconds(os.path.join(WORK, "mixed-shard%d" % k, "runs.csv")).values()))
        shard_walls.append(wall)
    print("| --shard 1/2, 2/2 (by estimated cost), 1 thread each | %.3f | %s |"
          % (busiest_share(loads), " and ".join("%.2f" % w for w in shard_walls)))
    half = len(times) // 2
    print("| by count: first half / second half (same measured times) | %.3f | – |"
          % busiest_share([sum(times[:half]), sum(times[half:])]))
    print("| by count: round robin (same measured times) | %.3f | – |"
          % busiest_share([sum(times[0::2]), sum(times[1::2])]))
    print()


def estimate():
    wall, times = one_thread("n20-exact.json", os.path.join(WORK, "n20"))
    mean = statistics.mean(times)
    half = 1.96 * statistics.stdev(times) / len(times) ** 0.5
    instances = 16 * 10000
    cores = 64
    # Dynamic balancing over 160,000 instances: the tail is at most the dearest instance.
    hours = (instances * mean / cores + max(times)) / 3600
    spread = instances * half / cores / 3600
    print("N = 20, 16 alphas x 3 seeds, enumerate + potential-max + optimum on one core: %.0f s wall; "
          "per instance mean %.2f ± %.2f s (95%%), max %.1f s." % (wall, mean, half, max(times)))
    print("10,000 seeds (160,000 instances) on %d cores: %.1f ± %.1f h (%.0f core-hours)."
          % (cores, hours, spread, instances * mean / 3600))


try:
    speedup()
    balance()
    if "--estimate" in sys.argv:
        estimate()
finally:
    shutil.rmtree(WORK, ignore_errors=True)
