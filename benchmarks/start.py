#!/usr/bin/env python
"""flexcreep start-up benchmark: what a user waits for at the shell, cold and warm.

    python benchmarks/start.py [--repeats 3] [--shell-repeats 5] [--out bench-out]

A benchmark, not a test: it prints two tables and writes ``<out>/start.json``. See
benchmarks/README.md ("Start-up"). Every command is `python -m flexcreep.cli ...` in a
subprocess (Python start-up, imports, the command, its files, the pictures' renderer): wall
clock and CPU time (the child's and its children's: what other jobs on the machine inflate
least), and the load average when it started. The form cache is a temporary
``XDG_CACHE_HOME`` of its own: empty for the cold run (a new user without set-up's warming),
then filled by ``flexcreep warm`` (what scripts/setup.sh does) for the first run after set-up
and the next ones. In a checkout whose set-up is done (``.venv`` there), the warm default run
is also timed as a user starts it, ``bash scripts/run.sh`` (set-up's check included, the
user's form cache). The second table is the import time per top-level package (``python -X
importtime``, self times summed) and the imports' share of that command's wall clock.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

from benchmarks.core import banner, finish, table  # noqa: E402

TARGETS = {"run": 3.0, "validate": 1.5, "explain": 1.5}  # wall seconds from the shell (issue 13)
IMPORT = re.compile(r"import time:\s+(\d+) \|\s+\d+ \|\s*(\S+)")


def command(args: list[str], cache: str | None, importtime: bool = False, shell: bool = False) -> dict:
    """`python -m flexcreep.cli ARGS` with the form cache in ``cache`` (None: the user's), or
    with ``shell`` `bash scripts/run.sh ARGS`: wall and CPU seconds, the load average at its
    start, a run's summary.json total, and with ``importtime`` the import seconds per package."""
    env = {**os.environ, **({} if cache is None else {"XDG_CACHE_HOME": cache})}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    with tempfile.TemporaryDirectory(prefix="flexcreep-bench-start-") as tmp:
        out = ["--out", tmp, "--quiet"] if args[0] == "run" else []
        flags = ["-X", "importtime"] if importtime else []
        argv = ["bash", str(ROOT / "scripts" / "run.sh")] if shell else [sys.executable, *flags, "-m", "flexcreep.cli"]
        load = os.getloadavg()[0]
        before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
        proc = subprocess.run([*argv, *args, *out], cwd=ROOT, env=env, capture_output=True, text=True)
        wall, after = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise RuntimeError(f"flexcreep {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
        cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
        result = {"wall_seconds": wall, "cpu_seconds": cpu, "load_average": load}
        if args[0] == "run":
            result["run_total_seconds"] = json.loads((Path(tmp) / "summary.json").read_text())["wall_seconds"]["total"]
    if importtime:
        seconds: collections.Counter[str] = collections.Counter()
        for name, us in ((m.group(2), int(m.group(1))) for m in IMPORT.finditer(proc.stderr)):
            seconds[name.split(".")[0]] += us / 1e6
        result["import_seconds"] = dict(seconds.most_common())
    return result


def repeated(args: list[str], cache: str | None, repeats: int, shell: bool = False) -> dict:
    """``repeats`` runs of a command: each one's numbers, and the best and the median wall, CPU
    and load average."""
    runs = [command(args, cache, shell=shell) for _ in range(repeats)]
    summary = {"runs": runs}
    for clock in ("wall_seconds", "cpu_seconds", "load_average"):
        values = [r[clock] for r in runs]
        summary[clock] = {"best": min(values), "median": statistics.median(values)}
    return summary


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3, help="runs of each warm command (default 3)")
    p.add_argument("--shell-repeats", type=int, default=5, help="runs of `bash scripts/run.sh` (default 5)")
    p.add_argument("--out", default="bench-out", help="output folder (default: bench-out)")
    args = p.parse_args(argv)
    out = Path(args.out)
    info, t_start = banner("start-up", False)
    run_target, light_target = TARGETS["run"], TARGETS["validate"]
    with tempfile.TemporaryDirectory(prefix="flexcreep-bench-forms-") as cache:
        cases = {"run, form cache empty (no set-up warming)": (None, command(["run"], cache))}
    with tempfile.TemporaryDirectory(prefix="flexcreep-bench-forms-") as cache:
        cases["flexcreep warm (set-up, empty cache)"] = (None, command(["warm"], cache))
        cases["flexcreep warm again (warm cache)"] = (None, command(["warm"], cache))
        cases["run: the first after set-up"] = (run_target, command(["run"], cache))
        cases["run: the next ones"] = (run_target, repeated(["run"], cache, args.repeats))
        for name in ("validate", "explain"):
            cases[name] = (light_target, repeated([name], cache, args.repeats))
        traced = {name: command([name], cache, importtime=True) for name in ("run", "validate")}
    if (ROOT / ".venv" / "bin" / "flexcreep").exists():  # set-up done here: what a user types
        cases["bash scripts/run.sh (set-up done)"] = (run_target, repeated(["run"], None, args.shell_repeats, True))
    imports = {name: r["import_seconds"] for name, r in traced.items()}

    def cells(target: float | None, r: dict) -> list[str]:
        once = "runs" not in r
        stat = (lambda key, _: r[key]) if once else (lambda key, which: r[key][which])
        totals = [x["run_total_seconds"] for x in ([r] if once else r["runs"]) if "run_total_seconds" in x]
        wall = stat("wall_seconds", "best")
        return [
            f"{wall:.2f}",
            f"{stat('cpu_seconds', 'best'):.2f}",
            "" if once else f"{stat('wall_seconds', 'median'):.2f}",
            "" if once else f"{stat('cpu_seconds', 'median'):.2f}",
            f"{statistics.median(totals):.2f}" if totals else "",
            f"{stat('load_average', 'median'):.1f}",
            "" if target is None else f"≤ {target:g}: {'PASS' if wall <= target else 'MISS'}",
        ]

    texts = [
        table(
            "Start-up from the shell: `python -m flexcreep.cli COMMAND` (default scene; a run writes XDMF, "
            "probes.png and link_peak.png) [s]",
            ["command", "wall best", "CPU best", "wall median", "CPU median", "run total", "load", "target (wall)"],
            [[name, *cells(target, r)] for name, (target, r) in cases.items()],
            f"wall and CPU (user + sys): the whole command, its children included; run total: summary.json; "
            f"load: the 1-minute load average at the start (the median of the repeats); repeated commands: "
            f"{args.repeats} runs, run.sh {args.shell_repeats}; the target is met by the best wall",
        )
    ]
    packages = list(dict.fromkeys([*list(imports["run"])[:10], *list(imports["validate"])[:6]]))
    totals = {c: sum(imports[c].values()) for c in ("run", "validate")}
    texts.append(
        table(
            "Imports per top-level package (`python -X importtime`, self times summed) [s]",
            ["package", "run", "validate"],
            [[p, *(f"{imports[c].get(p, 0):.3f}" for c in ("run", "validate"))] for p in packages]
            + [["all", *(f"{totals[c]:.3f}" for c in ("run", "validate"))]]
            + [["share of the wall", *(f"{totals[c] / traced[c]['wall_seconds']:.0%}" for c in ("run", "validate"))]],
            "share: all imports over the wall clock of the same command under -X importtime (which slows imports)",
        )
    )
    out.mkdir(parents=True, exist_ok=True)
    payload = {"cases": {name: r for name, (_, r) in cases.items()}, "imports": imports, "targets": TARGETS}
    return finish(out, "start.json", [], {**payload, "tables": texts}, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
