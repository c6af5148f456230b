"""platoon: exact optimisation and benchmarking of the multi-fleet platoon matching game.

A thin layer over the same C++ libraries as the ``platoon`` command: every solver of the
registry, the study harness, the worst-case search, the Markov chain analyses and the
``.nfg`` export, with NumPy arrays in and out and errors as Python exceptions.

    >>> import platoon
    >>> game = platoon.load("instances/paper-5-vehicles.json")
    >>> ne = platoon.solve(game, "enumerate")
    >>> ne.equilibrium_count, ne.poa, ne.pos

Errors: bad input raises :class:`InvalidInput` (a ``ValueError``) whose ``path`` and
``reason`` are what the command prints; running out of memory raises ``MemoryError``; a
bug inside raises ``RuntimeError``. A limit (time, nodes, memory) is not an error: the
result's ``status`` is ``"limit-reached"`` and ``stop_reason`` says which. Ctrl-C during
any long call raises ``KeyboardInterrupt`` within a fraction of a second; the GIL is
released while the C++ code runs, so several threads may solve at once.
"""

from __future__ import annotations

import csv as _csv
import json as _json
import math as _math
import os as _os
import tempfile as _tempfile
from typing import Any, Iterable, Mapping, Sequence

import numpy as _np

from . import _platoon
from ._platoon import InvalidInput, Instance, Result

__all__ = [
    "InvalidInput", "Instance", "Result", "StudyResult", "load", "from_json", "from_data", "generate",
    "solvers", "solver", "solve", "evaluate", "export_nfg", "analyze_dynamics", "study", "search_worst",
    "network_solve", "network_generate",
]
__version__ = "0.1"

InvalidInput.__doc__ = (
    "Bad input: ``path`` names where (a JSON path such as ``vehicles[3].window``, an option or "
    "argument name), ``reason`` says what is wrong; ``str(error)`` is ``path: reason``, as the "
    "command prints it. A ``ValueError``."
)


def _invalid(path: str, reason: str) -> InvalidInput:
    error = InvalidInput(f"{path}: {reason}" if path else reason)
    error.path = path
    error.reason = reason
    return error


# ---------------------------------------------------------------------------------------
# Instances


def load(path: str | _os.PathLike) -> Instance:
    """Reads an instance file (``platoon-instance/1``); its name defaults to the file name."""
    return Instance.load(_os.fspath(path))


def from_json(text: str | Mapping[str, Any], name: str = "instance") -> Instance:
    """An instance from ``platoon-instance/1`` JSON text, or from the same document as a dict."""
    if not isinstance(text, str):
        text = _json.dumps(text, allow_nan=False)
    return Instance.from_json(text, name)


def _column(values: Any, n: int | None, path: str, kind: str) -> list:
    array = _np.asarray(values)
    if array.ndim != 1:
        raise _invalid(path, f"must be one-dimensional (one entry per vehicle), got shape {array.shape}")
    if n is not None and len(array) != n:
        raise _invalid(path, f"has {len(array)} entries, the vehicles are {n}")
    if kind == "number":
        if array.dtype.kind not in "iuf":
            raise _invalid(path, f"must hold numbers, got dtype {array.dtype}")
        bad = _np.flatnonzero(~_np.isfinite(array.astype(float)))
        if len(bad):
            raise _invalid(f"{path}[{bad[0]}]", "must be a finite number")
        return array.astype(float).tolist()
    return [str(x) for x in array.tolist()]


def from_data(destination: Sequence[str], preferred: Any, window: Any = 500.0, *,
              network: str | Mapping[str, Any] | Instance = "paper", fleet: Sequence[str] | None = None,
              ids: Sequence[str] | None = None, saving: Mapping[str, Any] | None = None,
              deviation: Mapping[str, Any] | None = None, name: str = "instance") -> Instance:
    """Builds an instance from per-vehicle columns (lists or NumPy arrays, vehicle order).

    destination: node names of the network; preferred: t_i in seconds; window: a half-width
    for all (seconds), one per vehicle, or an (N, 2) array of [earliest, latest]; network:
    "paper" (the paper's 13-node tree), a dict {"origin": ..., "edges": [{"from", "to",
    "length"}, ...]} or an Instance whose network to take; fleet: an owner per vehicle
    (empty string: a fleet of its own); ids default to "1".."N"; saving and deviation
    default to the paper's (follower kp 5e-5, linear kt 0.015). The result is checked by
    the instance file's rules: an error names the same JSON path (``vehicles[3].window``).
    """
    destinations = _column(destination, None, "destination", "text")
    n = len(destinations)
    times = _column(preferred, n, "preferred", "number")
    widths = _np.asarray(window)
    if widths.ndim == 0:
        half = _column(_np.full(n, widths), n, "window", "number")
        bounds = [[t - w, t + w] for t, w in zip(times, half)]
    elif widths.ndim == 1:
        half = _column(widths, n, "window", "number")
        bounds = [[t - w, t + w] for t, w in zip(times, half)]
    elif widths.ndim == 2 and widths.shape == (n, 2):
        lo = _column(widths[:, 0], n, "window[:, 0]", "number")
        hi = _column(widths[:, 1], n, "window[:, 1]", "number")
        bounds = [[a, b] for a, b in zip(lo, hi)]
    else:
        raise _invalid("window", f"expected a number, N half-widths or an (N, 2) array, got shape {widths.shape}")
    names = _column(ids, n, "ids", "text") if ids is not None else [str(i + 1) for i in range(n)]
    owners = _column(fleet, n, "fleet", "text") if fleet is not None else None
    if isinstance(network, Instance):
        net = network._document()["network"]
    elif isinstance(network, str):
        if network != "paper":
            raise _invalid("network", f'expected "paper", a dict or an Instance, got "{network}"')
        net = generate(1, 0)._document()["network"]
    else:
        net = dict(network)
    vehicles = []
    for k in range(n):
        v = {"id": names[k], "destination": destinations[k], "preferred": times[k], "window": bounds[k]}
        if owners is not None and owners[k]:
            v["fleet"] = owners[k]
        vehicles.append(v)
    document = {
        "format": "platoon-instance/1", "name": name, "network": net,
        "saving": dict(saving) if saving is not None else {"model": "follower", "kp": 5e-5},
        "deviation": dict(deviation) if deviation is not None else {"model": "linear", "kt": 0.015},
        "vehicles": vehicles,
    }
    return Instance.from_json(_json.dumps(document, allow_nan=False), name)


def generate(vehicles: int, alpha: float, *, network: str = "paper", nodes: int | None = None,
             window: float = 500.0, seed: int = 1, fleets: int = 0, fleet_split: str = "uniform",
             fleet_shares: Sequence[float] | None = None) -> Instance:
    """A random instance, the same draw as ``platoon generate`` with the same arguments.

    Preferred times U(0, alpha) s, windows of +-window s, destinations uniform on the
    network's nodes ("paper", or "random": a random tree of ``nodes`` nodes). fleets > 0
    gives the trucks to owners F1..Fk ("uniform": each truck at random, "destination":
    each destination with its trucks, or fleet_shares: owner j with that weight), the same
    draw as a study's ``fleets`` key.
    """
    if nodes is not None and network == "paper":
        raise _invalid("nodes", "applies to network='random' only (the paper's network has 13 nodes)")
    shares = list(fleet_shares) if fleet_shares is not None else []
    if shares:
        if fleets not in (0, len(shares)):
            raise _invalid("fleets", f"fleet_shares gives {len(shares)} owners, fleets says {fleets}")
        fleets, fleet_split = len(shares), "shares"
    elif fleet_split != "uniform" and fleets == 0:
        raise _invalid("fleet_split", "applies with fleets=K only")
    if not isinstance(seed, int) or seed < 0 or seed >= 2**64:
        raise _invalid("seed", f"must be a whole number in [0, 2^64), got {seed!r}")
    return _platoon._generate(network, 13 if nodes is None else int(nodes), int(vehicles), float(alpha),
                              float(window), seed, int(fleets), fleet_split, shares)


def network_solve(network: Mapping[str, Any] | str | _os.PathLike, solver: str = "best-response", *,
                  max_profiles: float = 1e6) -> dict:
    """The network game (trucks meeting at hubs; the manual's "The network game" page) of a
    ``platoon-network/1`` file or document (a dict or JSON text), as ``platoon network
    solve`` reports it: solver "best-response" (Algorithm 1) or "enumerate" (every pure NE
    with W*, max potential, PoA and PoS, by brute force over at most ``max_profiles`` plan
    profiles)."""
    if solver not in ("best-response", "enumerate"):
        raise _invalid("solver", f"unknown network solver {solver!r} (expected best-response or enumerate)")
    if isinstance(network, Mapping):
        return _platoon._network_solve(_json.dumps(network, allow_nan=False), True, solver, float(max_profiles))
    text = _os.fspath(network)
    if text.lstrip().startswith("{"):
        return _platoon._network_solve(text, True, solver, float(max_profiles))
    return _platoon._network_solve(text, False, solver, float(max_profiles))


def network_generate(hubs: int = 10, trucks: int = 1000, *, window: float = 500.0, max_wait: float = 600.0,
                     waiting_cost: float = 0.015, seed: int = 1) -> dict:
    """A day of trucks on a corridor of hubs as a ``platoon-network/1`` document (a dict),
    the same draw as ``platoon network generate`` with the same arguments."""
    if not isinstance(seed, int) or seed < 0 or seed >= 2**64:
        raise _invalid("seed", f"must be a whole number in [0, 2^64), got {seed!r}")
    if int(hubs) < 2:
        raise _invalid("hubs", "a corridor needs at least 2 hubs")
    if int(trucks) < 1:
        raise _invalid("trucks", "needs at least 1 truck")
    return _platoon._network_generate(int(hubs), int(trucks), float(window), float(max_wait), float(waiting_cost),
                                      seed)


def _instance(value: Instance | str | _os.PathLike) -> Instance:
    if isinstance(value, Instance):
        return value
    if isinstance(value, (str, _os.PathLike)):
        return load(value)
    raise TypeError(f"expected a platoon.Instance or a path, got {type(value).__name__}")


def _vehicles_doc(self: Instance) -> list[dict]:
    """The vehicles as dicts (id, destination, preferred, earliest, latest, fleet)."""
    return [dict(id=i, destination=d, preferred=p, earliest=e, latest=l, fleet=f)
            for i, d, p, e, l, f in zip(self.ids, self.destinations, self.preferred.tolist(),
                                        self.earliest.tolist(), self.latest.tolist(), self.fleets)]


def _network_doc(self: Instance) -> dict:
    """The road tree: {"origin": name, "edges": [{"from", "to", "length"}, ...]} (metres)."""
    return self._document()["network"]


Instance.vehicles = property(_vehicles_doc)
Instance.network = property(_network_doc)
Instance.from_data = staticmethod(from_data)
Instance.generate = staticmethod(generate)
Instance.__repr__ = lambda self: (f"<platoon.Instance {self.name!r}: {self.vehicle_count} vehicles, "
                                  f"{len(self.slots)} slots>")


# ---------------------------------------------------------------------------------------
# Solvers


def solvers() -> list[dict]:
    """Every registered solver: name, description, exact, maximises, options (each with
    name, keyword, type, default, min, max, choices, description) and csv_columns."""
    return _platoon._solvers()


def solver(name: str) -> dict:
    """One solver's entry of :func:`solvers`; InvalidInput listing the names otherwise."""
    for entry in solvers():
        if entry["name"] == name:
            return entry
    names = ", ".join(e["name"] for e in solvers())
    raise _invalid("solver", f'unknown solver "{name}" (known: {names})')


def solve(instance: Instance | str | _os.PathLike, solver: str = "best-response", *, time_limit: float = 0,
          node_limit: int = 0, memory_limit: float = 4096, trace: bool = False, **options: Any) -> Result:
    """Solves an instance with a registered solver; the same solve as ``platoon solve``.

    time_limit: wall-clock seconds (0: none); node_limit: search nodes, or sweeps for the
    dynamics (0: none); memory_limit: MiB of resident memory; trace: record every move of
    the dynamics. Every other keyword is one of the solver's own options, with - written
    as _ (max_listed=0 for --max-listed 0), checked exactly as the command checks them.
    A limit gives a result whose status is "limit-reached" (see stop_reason), not an
    exception. Each solver's options are listed below.
    """
    return _platoon._solve(_instance(instance), solver, float(time_limit), float(node_limit), float(memory_limit),
                           bool(trace), options)


def _result_repr(self: Result) -> str:
    figures = f"W={self.welfare:.6g}, potential={self.potential:.6g}"
    count = self.equilibrium_count
    if count is not None:
        figures += f", {count} NE" + ("" if self.equilibrium_count_exact else " at least")
    return f"<platoon.Result {self.solver}: {self.status}, {figures}>"


Result.__repr__ = _result_repr
Result.__doc__ = (
    "One solve's result. status, stop_reason, message; profile (slot indices) and departures, "
    "utilities (NumPy, vehicle order); welfare, potential, fuel_saving, deviation_cost, "
    "non_platooning_share, bound; equilibria (listed NE as an (n, N) array of departures), "
    "equilibrium_count (an exact int), poa, pos (None unless exact) and their bounds; report "
    "(the solver's own members of the solution JSON); to_json() is the command's output."
)


def _solution_text(instance: Instance, departures: Any) -> str:
    if isinstance(departures, Result):
        departures = departures.departures
    if isinstance(departures, Mapping):
        mapping = dict(departures)
    else:
        times = _column(departures, instance.vehicle_count, "departures", "number")
        mapping = dict(zip(instance.ids, times))
    return _json.dumps({"format": "platoon-solution/1", "departures": mapping}, allow_nan=False)


def evaluate(instance: Instance | str | _os.PathLike, departures: Any) -> dict:
    """Every figure of a profile and whether it is an NE, as ``platoon evaluate`` reports it.

    departures: a Result, a dict of vehicle id to departure time, or N departure times in
    vehicle order (each a slot inside the vehicle's window).
    """
    game = _instance(instance)
    return _platoon._evaluate(game, _solution_text(game, departures))


def export_nfg(instance: Instance | str | _os.PathLike, rational: bool = False) -> str:
    """The game in Gambit's strategic-form .nfg format: payoffs as the shortest decimals of
    the doubles, or with rational=True as exact rationals of the file's decimals."""
    return _platoon._export_nfg(_instance(instance), bool(rational))


def analyze_dynamics(instance: Instance | str | _os.PathLike, rule: str = "best", *, start: Any = None,
                     betas: Iterable[float] = (0.5, 1, 2, 4, 8), max_states: int = 10_000_000,
                     max_profiles: int = 10_000_000, method: str = "auto", time_limit: float = 0,
                     memory_limit: float = 4096, output: str | _os.PathLike | None = None,
                     plots: bool = True) -> dict:
    """The dynamics as an exact Markov chain, as ``platoon analyze dynamics``.

    rule "best" or "better": where random-order play from ``start`` (default s = t) ends;
    "logit": logit-response dynamics at each beta (1/$). Returns {"report": the
    platoon-dynamics/1 document, "text": the command's text, "stopped": whether a limit
    stopped it}; with output, also writes dynamics.json, the CSV and (plots) its plot.
    """
    game = _instance(instance)
    start_text = "" if start is None else _solution_text(game, start)
    return _platoon._analyze_dynamics(game, start_text, rule, [float(b) for b in betas], int(max_states),
                                      int(max_profiles), method, float(time_limit), float(memory_limit),
                                      "" if output is None else _os.fspath(output), bool(plots))


# ---------------------------------------------------------------------------------------
# Studies and the worst-case search


def _number(text: str) -> Any:
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def _read_rows(path: str) -> list[dict]:
    if not _os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return [{k: _number(v) for k, v in row.items()} for row in _csv.DictReader(f)]


def _config_text(config: Any) -> tuple[str, str]:
    if config is None:
        return "", ""
    if isinstance(config, Mapping):
        return _json.dumps(config, allow_nan=False), ""
    if isinstance(config, (str, _os.PathLike)):
        path = _os.fspath(config)
        return _platoon._read_config_file(path), path
    raise TypeError(f"expected a config dict, a path or None, got {type(config).__name__}")


class StudyResult:
    """A finished study: ``rows`` (runs.csv as dicts, numbers as numbers, empty cells None),
    ``groups`` (summary.csv: per N x alpha x solver, means, shares and their intervals),
    ``comparisons`` (comparisons.csv: the paired comparisons), ``summary`` (summary.md),
    ``output`` (its directory), ``dataframe()`` (pandas), and the outcome's counts (``info``:
    rows, resumed, changed, limit_rows, seconds, ...)."""

    def __init__(self, info: dict):
        self.info = info
        self.output = info["output"]
        self.rows = _read_rows(_os.path.join(self.output, "runs.csv"))
        self.groups = _read_rows(_os.path.join(self.output, "summary.csv"))
        self.comparisons = _read_rows(_os.path.join(self.output, "comparisons.csv"))
        summary = _os.path.join(self.output, "summary.md")
        self.summary = open(summary).read() if _os.path.exists(summary) else ""

    def dataframe(self):
        """runs.csv as a pandas DataFrame (ImportError when pandas is not installed)."""
        import pandas
        return pandas.read_csv(_os.path.join(self.output, "runs.csv"))

    def __len__(self) -> int:
        return len(self.rows)

    def __repr__(self) -> str:
        return f"<platoon.StudyResult {len(self.rows)} rows in {self.output}>"


def study(config: Mapping[str, Any] | str | _os.PathLike | None = None, *, instances: str | None = None,
          output: str | _os.PathLike | None = None, threads: int = 0, plots: bool = False,
          progress: bool = True, skip_bad_files: bool = False, fresh: bool = False) -> StudyResult:
    """Runs a study, as ``platoon study``: a config (``platoon-study/1``) as a dict or a file
    path, None for the paper's study; or every instance file of ``instances``.

    output: the study's directory (default: a new temporary one; rerunning into the same
    directory resumes, fresh=True removes the earlier run's files first); threads: 0 for
    every core; plots: draw the matplotlib plots;
    progress: a progress bar on sys.stderr. Ctrl-C raises KeyboardInterrupt with the rows
    so far kept in output (run again to resume).
    """
    text, label = _config_text(config)
    out = _os.fspath(output) if output is not None else _tempfile.mkdtemp(prefix="platoon-study-")
    info = _platoon._study(text, label, "" if instances is None else _os.fspath(instances), out, int(threads),
                           bool(plots), bool(progress), bool(skip_bad_files), bool(fresh))
    return StudyResult(info)


def search_worst(config: Mapping[str, Any] | str | _os.PathLike | None = None, *,
                 output: str | _os.PathLike | None = None, threads: int = 0, plots: bool = False) -> dict:
    """The worst-case instance search, as ``platoon search-worst`` (config ``platoon-search/1``
    as a dict or path; None: the paper's box). Returns {"runs": runs.csv as dicts, "worst":
    worst.csv as dicts, "summary": summary.md, "output": the directory, "seconds"}."""
    text, label = _config_text(config)
    out = _os.fspath(output) if output is not None else _tempfile.mkdtemp(prefix="platoon-search-")
    info = _platoon._search_worst(text, label, out, int(threads), bool(plots))
    summary = _os.path.join(out, "summary.md")
    return {"output": out, "seconds": info["seconds"], "runs": _read_rows(_os.path.join(out, "runs.csv")),
            "worst": _read_rows(_os.path.join(out, "worst.csv")),
            "summary": open(summary).read() if _os.path.exists(summary) else ""}


def _options_doc() -> str:
    lines = ["", "Solvers and their options (from the registry):", ""]
    for entry in solvers():
        lines.append(f"{entry['name']}: {entry['description']}")
        for option in entry["options"]:
            limits = ""
            if option["min"] is not None:
                limits = f" in [{option['min']:g}, {option['max']:g}]"
            if option["choices"]:
                limits = " one of " + ", ".join(option["choices"])
            lines.append(f"    {option['keyword']} ({option['type']}, default {option['default']!r}{limits}): "
                         f"{option['description']}")
        lines.append("")
    return "\n".join(lines)


solve.__doc__ += _options_doc()
