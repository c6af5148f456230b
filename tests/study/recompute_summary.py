#!/usr/bin/python3
"""Recomputes a study's summary.md from its runs.csv alone, independently of the C++ code.

Usage: recompute_summary.py PLATOON_BINARY WORK_DIR

Runs the eight-solver study of issue 46 (the solvers this build has), then recomputes from
runs.csv every cell of summary.md's main table, "Against the social optimum W*", "Which
equilibrium each solver ends at" and "Paired comparisons", and the per-row comparison cells
that follow from the rows themselves (w_star, w_over_wstar, wstar_over_w, at_best_ne,
at_worst_ne, at_potential_max), with the rules docs/guide/studies.md states: Student t
(scipy's quantile), Wilson, and the percentile bootstrap with its splitmix64 draws. Exits 1
naming the first cells that differ.
"""
import csv
import json
import math
import os
import subprocess
import sys

from scipy import stats

TOL = 1e-9
Z = 1.959963984540054
EIGHT = ["best-response", "cooperative-local", "logit", "random-order", "potential-max", "optimum", "enumerate",
         "fleet-best-response"]
MASK = (1 << 64) - 1


def fixed(x, digits):
    text = "%.*f" % (digits, x)
    if text.startswith("-") and set(text[1:]) <= set("0."):
        return text[1:]
    return text


def mean(v):
    total = 0.0
    for x in v:
        total += x
    return total / len(v)


def student(v):
    m = mean(v)
    var = 0.0
    for x in v:
        var += (x - m) * (x - m)
    sd = math.sqrt(var / (len(v) - 1)) if len(v) > 1 else 0.0
    t = stats.t.ppf(0.975, len(v) - 1) if len(v) > 1 else 0.0
    return m, t * sd / math.sqrt(len(v))


def wilson(k, n):
    nn = float(n)
    p = k / nn
    denominator = 1 + Z * Z / nn
    centre = (p + Z * Z / (2 * nn)) / denominator
    half = Z * math.sqrt(p * (1 - p) / nn + Z * Z / (4 * nn * nn)) / denominator
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return p, low, high


def bootstrap(v):
    m = mean(v)
    if len(v) == 1:
        return m, m, m
    state = 1
    n = len(v)
    means = []
    for _ in range(2000):
        total = 0.0
        for _ in range(n):
            state = (state + 0x9E3779B97F4A7C15) & MASK
            z = state
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
            z = z ^ (z >> 31)
            total += v[z % n]
        means.append(total / n)
    means.sort()
    return m, means[math.floor(0.025 * 2000)], means[math.ceil(0.975 * 2000) - 1]


def bracket(interval, digits):
    if interval is None:
        return "–"
    e, lo, hi = interval
    return "%s [%s, %s]" % (fixed(e, digits), fixed(lo, digits), fixed(hi, digits))


def figure(v, digits, lo=-math.inf, hi=math.inf):
    if not v:
        return "–"
    m, h = student(v)
    if m - h < lo or m + h > hi:
        return bracket((m, max(lo, m - h), min(hi, m + h)), digits)
    return "%s ± %s" % (fixed(m, digits), fixed(h, digits))


def duration(v):
    m, h = student(v)
    magnitude = abs(m)
    unit, scale = ("µs", 1e6) if magnitude < 1e-3 else ("ms", 1e3) if magnitude < 1 else ("s", 1)
    return "%.1f ± %.1f %s" % (m * scale, h * scale, unit)


def num(cell):
    return float(cell) if cell != "" else None


def tables(md):
    """summary.md's tables by section heading ('' for the first): lists of cell lists."""
    out, section = {}, ""
    for line in md.splitlines():
        if line.startswith("## "):
            section = line[3:]
        elif line.startswith("| ") and not line.startswith("|---"):
            out.setdefault(section, []).append([c.strip() for c in line.strip()[1:-1].split(" | ")])
    return {k: rows[1:] for k, rows in out.items()}  # without the header row


def main():
    binary, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    listed = subprocess.run([binary, "solvers"], check=True, capture_output=True, text=True).stdout
    have = {line.split(":")[0] for line in listed.splitlines() if line and not line.startswith(" ")}
    solvers = [s for s in EIGHT if s in have]
    config = {"format": "platoon-study/1", "vehicles": [8], "seeds": 10, "alphas": [300, 900, 1500],
              "solvers": solvers}
    with open(os.path.join(work, "eight.json"), "w") as f:
        json.dump(config, f)
    out = os.path.join(work, "out")
    subprocess.run([binary, "study", os.path.join(work, "eight.json"), "--output", out, "--fresh", "--no-plots"],
                   check=True, capture_output=True)
    with open(os.path.join(out, "runs.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(out, "summary.md")) as f:
        printed = tables(f.read())
    problems = []

    def check(where, expected, got):
        if expected != got:
            problems.append("%s: recomputed %r, summary.md has %r" % (where, expected, got))

    def check_rows(where, expected, got):
        check(where + ": rows", len(expected), len(got))
        for e, g in zip(expected, got):
            check("%s, row %s" % (where, " ".join(e[:4])), e, g)

    # Per-row cells that follow from the instance's rows.
    by_instance = {}
    for r in rows:
        by_instance.setdefault((r["N"], r["alpha"], r["group"], r["instance"]), []).append(r)
    for key, inst in by_instance.items():
        w_stars = [float(r["welfare"]) for r in inst if r["solver"] == "optimum" and r["status"] == "optimal"]
        w_stars += [float(r["social_optimum"]) for r in inst if r.get("social_optimum_proven") == "true"]
        pm = [float(r["potential"]) for r in inst if r["solver"] == "potential-max" and r["status"] == "optimal"]
        en = [r for r in inst if r["solver"] == "enumerate" and r["equilibrium_count_exact"] == "true"]
        for r in inst:
            where = "runs.csv %s %s" % (r["instance"], r["solver"])
            w = float(r["welfare"])
            if w_stars:
                ws = max(w_stars)
                if abs(num(r["w_star"]) - ws) > TOL:
                    problems.append(where + ": w_star")
                if ws > TOL and abs(num(r["w_over_wstar"]) - w / ws) > 1e-12:
                    problems.append(where + ": w_over_wstar")
                if w > 0 and abs(num(r["wstar_over_w"]) - ws / w) > 1e-12:
                    problems.append(where + ": wstar_over_w")
            if pm:
                expected = "true" if float(r["potential"]) >= max(pm) - TOL else "false"
                check(where + " at_potential_max", expected, r["at_potential_max"])
            if en:
                eq = r["is_equilibrium"] == "true"
                check(where + " at_best_ne", "true" if eq and w >= float(en[0]["welfare"]) - TOL else "false",
                      r["at_best_ne"])
                check(where + " at_worst_ne", "true" if eq and w <= float(en[0]["worst_welfare"]) + TOL else "false",
                      r["at_worst_ne"])

    # Groups in the order of summary.md: N, alpha, then the solvers in the rows' order.
    groups, order = {}, []
    for r in rows:
        key = (int(r["N"]), float(r["alpha"]), r["solver"])
        if key not in groups:
            groups[key] = []
            order.append(key)
        groups[key].append(r)
    order.sort(key=lambda k: (k[0], k[1]))

    def values(g, column):
        return [float(r[column]) for r in g if r[column] != ""]

    def share(g, column):
        known = [r[column] for r in g if r[column] != ""]
        return wilson(sum(1 for c in known if c == "true"), len(known)) if known else None

    main_rows = printed.get("", [])
    check("main table rows", len(order), len(main_rows))
    for key, cells in zip(order, main_rows):
        g = groups[key]
        expected = [str(key[0]), "%g" % key[1], key[2], str(len(g)),
                    str(sum(1 for r in g if r["status"] == "limit-reached")), figure(values(g, "fuel_saving"), 2),
                    figure(values(g, "non_platooning_share"), 3, 0, 1), figure(values(g, "welfare"), 2),
                    figure(values(g, "poa"), 3, 1), figure(values(g, "pos"), 3, 1), duration(values(g, "seconds"))]
        check("main table %s" % (key,), expected, cells)

    against = printed.get("Against the social optimum W*", [])
    expected_rows = []
    for key in order:
        g = [r for r in groups[key] if r["w_star"] != ""]
        if not g:
            continue
        ratios = values(g, "w_over_wstar")
        inverse = [float(r["wstar_over_w"]) if r["wstar_over_w"] != "" else math.inf for r in g]
        at = sum(1 for r in g if float(r["welfare"]) >= float(r["w_star"]) - TOL)
        expected_rows.append([str(key[0]), "%g" % key[1], key[2], str(len(g)), bracket(bootstrap(ratios), 3),
                              fixed(min(ratios), 3), "∞" if math.isinf(max(inverse)) else fixed(max(inverse), 3),
                              bracket(wilson(at, len(g)), 2)])
    check_rows("against W* table", expected_rows, against)

    selection = printed.get("Which equilibrium each solver ends at", [])
    expected_rows = []
    for key in order:
        g = groups[key]
        known = [r for r in g if r["at_best_ne"] != ""]
        if not known or values(g, "worst_welfare"):
            continue
        q = values(g, "ne_quantile")
        expected_rows.append([str(key[0]), "%g" % key[1], key[2], str(len(known)),
                              bracket(share(g, "is_equilibrium"), 2), bracket(share(g, "at_best_ne"), 2),
                              bracket(share(g, "at_worst_ne"), 2),
                              "%s (%d)" % (bracket(bootstrap(q) if q else None, 2), len(q)),
                              bracket(share(g, "at_potential_max"), 2)])
    check_rows("selection table", expected_rows, selection)

    # The default pairs: every solver against optimum, then against best-response.
    pairs = [(s, "optimum") for s in solvers if s != "optimum"]
    pairs += [(s, "best-response") for s in solvers if s not in ("optimum", "best-response")]
    expected_rows = []
    for a, b in pairs:
        places = {}
        for (n, alpha, group, instance), inst in by_instance.items():
            mine = {r["solver"]: r for r in inst}
            if a not in mine or b not in mine:
                continue
            for place in ((int(n), float(alpha)), (int(n), math.inf)):
                ta, tb = float(mine[a]["seconds"]), float(mine[b]["seconds"])
                places.setdefault(place, []).append((float(mine[a]["welfare"]) - float(mine[b]["welfare"]),
                                                     mine[a]["departures"] == mine[b]["departures"],
                                                     ta / tb if ta > 0 and tb > 0 else None))
        for place in sorted(places):
            sample = places[place]
            d = [x for x, _, _ in sample]
            ratios = sorted(r for _, _, r in sample if r is not None)
            k = len(ratios) // 2
            ratio = (ratios[k] if len(ratios) % 2 else (ratios[k - 1] + ratios[k]) / 2) if ratios else None
            n = len(d)
            m, h = student(d)
            expected_rows.append([str(place[0]), "all" if math.isinf(place[1]) else "%g" % place[1], a, b, str(n),
                                  "%s ± %s" % (fixed(m, 2), fixed(h, 2)),
                                  bracket(wilson(sum(1 for x in d if x > TOL), n), 2),
                                  bracket(wilson(sum(1 for x in d if abs(x) <= TOL), n), 2),
                                  bracket(wilson(sum(1 for x in d if x < -TOL), n), 2),
                                  bracket(wilson(sum(1 for _, same, _ in sample if same), n), 2),
                                  "–" if ratio is None else "%.3g" % ratio])
    check_rows("paired table", expected_rows, printed.get("Paired comparisons", []))

    for p in problems[:20]:
        print(p, file=sys.stderr)
    if problems:
        print("%d cells differ" % len(problems), file=sys.stderr)
        return 1
    print("summary.md recomputed from runs.csv: %d main rows, %d against W*, %d selection, %d paired, all equal"
          % (len(main_rows), len(against), len(selection), len(printed.get("Paired comparisons", []))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
