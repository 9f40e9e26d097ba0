#!/usr/bin/env python
"""flexcreep core benchmark: end-to-end cost, per-step cost, and speed against error.

    python benchmarks/core.py [--out bench-out] [--quick]        (or: make bench)

A benchmark, not a test: it measures, prints aligned tables, and writes
``<out>/core.json``, ``<out>/work_precision.png`` and ``<out>/tip_deflection.png``.
Targets are reported as PASS/MISS; nothing fails on time. See benchmarks/README.md.

1. Default scene end to end (in-process ``run()``, warm form cache; and the CLI as a
   subprocess, Python start-up included).
2. Per-step cost of the time loop (``GeneralizedAlpha.step`` on a ``SwingingLink``) and of
   the probe diagnostics, against the number of modes and the mesh size; and the same on
   the one-body Tree the fast path stands for.
3. Work-precision: tip transverse deflection error against wall time for mesh, mode-count
   and time-step sweeps, each against a converged reference.
4. The compiled time step (multibody.compiled) against the Python path: the bare step, the
   user's step (run()'s loop with probe recording, wall and CPU) and the start-up from the
   shell with numba's cache empty and warm.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpi4py import MPI  # noqa: E402

from flexcreep.bench import time_loop_cpu  # noqa: E402
from flexcreep.coupling.run import Timer, build_body, run  # noqa: E402
from flexcreep.io.probes import read_csv  # noqa: E402
from flexcreep.multibody.compiled import CompiledLink  # noqa: E402
from flexcreep.multibody.integrators import GeneralizedAlpha  # noqa: E402
from flexcreep.multibody.system import SwingingLink  # noqa: E402
from flexcreep.multibody.tree import Joint, Tree, TreeBody  # noqa: E402
from flexcreep.scene.builder import build  # noqa: E402
from flexcreep.scene.schema import load  # noqa: E402

COMM = MPI.COMM_WORLD
TARGET_TOTAL_S = 5.0  # default scene, end to end (in-process run(), warm cache)
TARGET_STEP_US = 100.0  # time loop per step, up to 10 modes
TARGET_KERNEL_US = 20.0  # the compiled step in run(), probes included, up to 10 modes (issue 13)
NO_FILES = ["output.xdmf=false", "output.plots=false"]  # sweeps need probes.csv only
KERNELS = {"python": SwingingLink, "compiled": CompiledLink}  # simulation.kernel -> the link class


# -- helpers -------------------------------------------------------------------------------
def table(title: str, headers: list[str], rows: list[list], note: str = "") -> str:
    """An aligned plain-text table (numbers right-aligned, text left-aligned)."""
    cells = [[str(c) for c in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    numeric = [all(_is_number(r[i]) for r in cells) for i in range(len(headers))]

    def line(values):
        return "  ".join(v.rjust(w) if num else v.ljust(w) for v, w, num in zip(values, widths, numeric)).rstrip()

    out = [title, line(headers), "  ".join("-" * w for w in widths)]
    out += [line(r) for r in cells]
    if note:
        out.append(note)
    text = "\n".join(out)
    print(text + "\n", flush=True)
    return text


def _is_number(s: str) -> bool:
    try:
        float(s.replace("%", ""))
        return True
    except ValueError:
        return s in ("-", "")


def verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def mesh_label(order: int, divisions) -> str:
    return f"P{order} [{divisions[0]},{divisions[1]}]"


def run_scene(overrides: list[str], repeats: int) -> dict:
    """Run the default scene with ``overrides`` ``repeats`` times; keep the fastest (by
    summary total). Returns its summary, the run() call's own wall time and tip_uy(t)."""
    best = None
    totals = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory(prefix="flexcreep-bench-") as tmp:
            plan = build(load(None, overrides))
            t0 = time.perf_counter()
            summary = run(plan, Path(tmp), COMM, progress=False)
            call = time.perf_counter() - t0
            header, data = read_csv(Path(tmp) / "probes.csv")
        totals.append(summary["wall_seconds"]["total"])
        if best is None or summary["wall_seconds"]["total"] < best["summary"]["wall_seconds"]["total"]:
            best = {
                "summary": summary,
                "call_seconds": call,
                "t": data[:, 0].copy(),
                "tip_uy": data[:, header.index("link_tip_uy")].copy(),
            }
    best["all_totals"] = totals
    return best


def series_error(t, y, t_ref, y_ref) -> float:
    """max_t |y − y_ref| / max_t |y_ref| on y's time grid (the reference grid contains it)."""
    if t[-1] > t_ref[-1] * (1 + 1e-12) + 1e-15:
        raise ValueError("reference series is shorter than the compared one")
    return float(np.max(np.abs(y - np.interp(t, t_ref, y_ref))) / np.max(np.abs(y_ref)))


def metrics(res: dict, ref: dict, label: str, **extra) -> dict:
    s, r = res["summary"], ref["summary"]
    body, rbody = s["bodies"]["link"], r["bodies"]["link"]
    wall = s["wall_seconds"]
    max_uy, max_ref = float(np.max(np.abs(res["tip_uy"]))), float(np.max(np.abs(ref["tip_uy"])))
    f1, f1_ref = body["frequencies_hz"][0], rbody["frequencies_hz"][0]
    return {
        "label": label,
        **extra,
        "dofs": body["dofs"],
        "modes": body["modes"],
        "dt": s["dt"],
        "steps": s["steps"],
        "error_tip_uy": series_error(res["t"], res["tip_uy"], ref["t"], ref["tip_uy"]),
        "max_abs_tip_uy": max_uy,
        "error_max_abs_tip_uy": abs(max_uy - max_ref) / max_ref,
        "f1_hz": f1,
        "error_f1": abs(f1 - f1_ref) / f1_ref,
        "wall_seconds": {
            k: wall.get(k, 0.0) for k in ("mesh", "assembly", "eigenproblem", "time stepping", "output", "total")
        },
        "run_call_seconds": res["call_seconds"],
        "all_totals": res["all_totals"],
        "microseconds_per_step": s["microseconds_per_step"],
    }


def wp_table(title: str, rows: list[dict], ref: dict, ref_label: str) -> str:
    headers = [
        "case",
        "dofs",
        "modes",
        "dt [s]",
        "err tip_uy",
        "err max|uy|",
        "f1 [Hz]",
        "err f1",
        "mesh",
        "assem",
        "eig",
        "step",
        "total [s]",
    ]

    def fmt(m, is_ref=False):
        w = m["wall_seconds"]
        e = (lambda x: "-") if is_ref else (lambda x: f"{x:.2e}")
        return [
            m["label"],
            m["dofs"],
            m["modes"],
            f"{m['dt']:.3g}",
            e(m["error_tip_uy"]),
            e(m["error_max_abs_tip_uy"]),
            f"{m['f1_hz']:.3f}",
            e(m["error_f1"]),
            f"{w['mesh']:.3f}",
            f"{w['assembly']:.3f}",
            f"{w['eigenproblem']:.3f}",
            f"{w['time stepping']:.3f}",
            f"{w['total']:.3f}",
        ]

    body = [fmt(m) for m in rows] + [fmt(ref, True)]
    note = (
        f"reference: {ref_label}. err tip_uy = max_t |tip_uy - ref| / max_t |ref|; "
        "err max|uy| and err f1 relative to the reference; wall seconds per phase "
        "(best of repeats; step = time stepping incl. probe recording)."
    )
    return table(title, headers, body, note)


def cli_run(*args: str, keep: Path | None = None, **env_extra: str) -> dict:
    """`python -m flexcreep.cli run --out DIR --quiet ARGS` as a subprocess (the default scene
    unless ARGS name one): its wall clock and CPU time, the run's own total (summary.json), the
    child's peak memory, the summary's kernel and µs/step, and the whole summary (``summary``).
    ``keep``: DIR, whose files stay (else a temporary folder)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.update(env_extra)
    with (
        tempfile.TemporaryDirectory(prefix="flexcreep-bench-cli-")
        if keep is None
        else contextlib.nullcontext(keep) as tmp
    ):
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-m", "flexcreep.cli", "run", "--out", tmp, "--quiet", *args],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        stdout, stderr = proc.stdout.read().decode(), proc.stderr.read().decode()
        proc.stdout.close()
        proc.stderr.close()
        if proc.returncode != 0:
            raise RuntimeError(f"flexcreep.cli run failed ({proc.returncode}):\n{stdout}\n{stderr}")
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    return {
        "wall_seconds": wall,
        "cpu_seconds": usage.ru_utime + usage.ru_stime,
        "run_total_seconds": summary["wall_seconds"]["total"],
        "peak_memory_mb": usage.ru_maxrss / 1024,
        "kernel": summary["kernel"],
        "microseconds_per_step": summary["microseconds_per_step"],
        "summary": summary,
    }


# -- 1. default scene end to end -----------------------------------------------------------
def end_to_end(out: Path, repeats: int) -> tuple[dict, list[str]]:
    print("== 1. default scene end to end ==", flush=True)
    texts = []
    warm = run_scene([], 1)  # warms the FFCx form cache and the mesh cache
    timed = [run_scene([], 1) for _ in range(repeats)]
    best = min(timed, key=lambda r: r["summary"]["wall_seconds"]["total"])
    s = best["summary"]
    w = s["wall_seconds"]
    other = w["total"] - sum(w.get(k, 0.0) for k in ("mesh", "assembly", "eigenproblem", "time stepping"))
    rows = [
        ["mesh (read cached .msh)", f"{w.get('mesh', 0):.4f}"],
        ["assembly (operators + reduction)", f"{w.get('assembly', 0):.4f}"],
        ["eigenproblem (SLEPc, 6 modes)", f"{w.get('eigenproblem', 0):.4f}"],
        ["time stepping (incl. probes + output)", f"{w.get('time stepping', 0):.4f}"],
        ["  of which output (XDMF writes)", f"{w.get('output', 0):.4f}"],
        ["other (set-up, initial state)", f"{other:.4f}"],
        ["total (summary.json)", f"{w['total']:.4f}"],
        ["run() call incl. probes.csv + plot", f"{best['call_seconds']:.4f}"],
    ]
    ok = w["total"] < TARGET_TOTAL_S
    texts.append(
        table(
            f"Default scene (paper arm, P2 [20,2], 6 modes, dt 1e-4, t_end 0.2 s): best of {repeats} "
            f"warm runs (first run {warm['summary']['wall_seconds']['total']:.3f} s total)",
            ["phase", "wall [s]"],
            rows,
            f"steps {s['steps']}, {s['microseconds_per_step']:.1f} µs/step (loop incl. probe recording, "
            f"excl. output), peak memory {s['peak_memory_mb']:.1f} MB (process max RSS), "
            f"dofs {s['bodies']['link']['dofs']}\n"
            f"target total < {TARGET_TOTAL_S:g} s: {verdict(ok)} ({w['total']:.3f} s)",
        )
    )

    # The CLI as a subprocess: Python start-up, imports, scene, run, files.
    cli = [cli_run() for _ in range(repeats)]
    best_cli = min(cli, key=lambda c: c["wall_seconds"])
    texts.append(
        table(
            f"CLI as a subprocess: `python -m flexcreep.cli run --out DIR --quiet` (best of {repeats})",
            ["quantity", "value"],
            [
                ["wall clock incl. Python start-up [s]", f"{best_cli['wall_seconds']:.3f}"],
                ["run total inside (summary.json) [s]", f"{best_cli['run_total_seconds']:.3f}"],
                ["start-up, imports, files [s]", f"{best_cli['wall_seconds'] - best_cli['run_total_seconds']:.3f}"],
                ["peak memory of the process [MB]", f"{best_cli['peak_memory_mb']:.1f}"],
                [f"wall clock < {TARGET_TOTAL_S:g} s", verdict(best_cli["wall_seconds"] < TARGET_TOTAL_S)],
            ],
        )
    )
    result = {
        "repeats": repeats,
        "first_run_total_seconds": warm["summary"]["wall_seconds"]["total"],
        "wall_seconds": w,
        "other_seconds": other,
        "run_call_seconds": best["call_seconds"],
        "all_totals": [r["summary"]["wall_seconds"]["total"] for r in timed],
        "steps": s["steps"],
        "microseconds_per_step": s["microseconds_per_step"],
        "peak_memory_mb": s["peak_memory_mb"],
        "dofs": s["bodies"]["link"]["dofs"],
        "frequencies_hz": s["bodies"]["link"]["frequencies_hz"],
        "target_total_seconds": TARGET_TOTAL_S,
        "meets_target": ok,
        "cli": {"runs": cli, "best": best_cli, "meets_target": best_cli["wall_seconds"] < TARGET_TOTAL_S},
    }
    return result, texts


# -- 2. per-step cost ----------------------------------------------------------------------
class _Counting:
    """Counts residual evaluations (Newton iterations) of a system."""

    def __init__(self, system):
        self.system = system
        self.calls = 0

    def residual(self, *args):
        self.calls += 1
        return self.system.residual(*args)


def loop_cost(body, plan, n: int, steps: int, repeats: int, tree: bool = False, link=SwingingLink) -> dict:
    """Per-step cost of the single link's time loop: on its fast path (``link``: SwingingLink, or
    CompiledLink for the compiled kernel), or with ``tree`` on the one-body Tree it stands for;
    diagnostics = probe_state (what the probes add)."""
    bplan = plan.bodies[0]
    reduced = body.reduce(n)
    bodies = [TreeBody(reduced, Joint(prescribed=bplan.motion))]
    system = Tree(bodies, plan.gravity) if tree else link.of_tree(bodies, plan.gravity)
    integrator = GeneralizedAlpha(plan.rho_inf, plan.dt, rtol=plan.newton_rtol)
    q0 = system.initial_coordinates(plan.initial, 0.0, np.zeros(n), np.zeros(n))
    s0 = integrator.initial_state(system, 0.0, q0, np.zeros(n))
    # Untimed pass: warm-up, Newton iterations per step, the states for the diagnostics (the
    # compiled link counts its own: a kernel's residuals are not seen from Python).
    compiled = hasattr(system, "compiled_step")
    counting = system if compiled else _Counting(system)
    states, s, evaluations = [], s0, 0
    for _ in range(steps):
        s = integrator.step(counting, s)
        evaluations += integrator.iterations + 1
        states.append(s)
    step_best = diag_best = math.inf
    for _ in range(repeats):
        s = s0
        t0 = time.perf_counter()
        for _ in range(steps):
            s = integrator.step(system, s)
        step_best = min(step_best, time.perf_counter() - t0)
    for _ in range(repeats):
        t0 = time.perf_counter()
        for st in states:
            system.probe_state(st.t, st.q, st.v, st.qdd)
        diag_best = min(diag_best, time.perf_counter() - t0)
    both_best = math.inf  # step and probe_state as the run calls them (the kernel's probes come with its step)
    for _ in range(repeats):
        s = s0
        t0 = time.perf_counter()
        for _ in range(steps):
            s = integrator.step(system, s)
            system.probe_state(s.t, s.q, s.v, s.qdd)
        both_best = min(both_best, time.perf_counter() - t0)
    return {
        "modes": n,
        "dofs": body.V.dofmap.index_map.size_global * body.V.dofmap.index_map_bs,
        "steps": steps,
        "repeats": repeats,
        "step_us": 1e6 * step_best / steps,
        "diagnostics_us": 1e6 * diag_best / steps,
        "step_and_probes_us": 1e6 * both_best / steps,
        "newton_iterations_per_step": (evaluations if compiled else counting.calls) / steps,
    }


def per_step(modes: tuple, meshes: list, steps: int, repeats: int) -> tuple[dict, list[str]]:
    print("== 2. per-step cost ==", flush=True)
    texts = []
    plan = build(load(None, NO_FILES))
    body = build_body(plan.bodies[0], COMM, Timer())
    by_modes = [loop_cost(body, plan, n, steps, repeats) for n in modes]
    by_mesh = []
    for order, div in meshes:
        mplan = build(load(None, [*NO_FILES, f"bodies.0.mesh.divisions={list(div)}", f"bodies.0.mesh.order={order}"]))
        mbody = build_body(mplan.bodies[0], COMM, Timer())
        row = loop_cost(mbody, mplan, 6, steps, repeats)
        row["mesh"] = mesh_label(order, div)
        by_mesh.append(row)
    by_tree = [loop_cost(body, plan, n, steps, repeats, tree=True) for n in modes]
    ok = all(r["step_us"] < TARGET_STEP_US for r in by_modes if r["modes"] <= 10)

    def fmt(r, first):
        return [
            first,
            r["dofs"],
            r["modes"],
            f"{r['newton_iterations_per_step']:.2f}",
            f"{r['step_us']:.1f}",
            f"{r['diagnostics_us']:.1f}",
            f"{r['step_us'] + r['diagnostics_us']:.1f}",
            verdict(r["step_us"] < TARGET_STEP_US),
        ]

    headers = [
        "mesh",
        "dofs",
        "modes",
        "Newton it/step",
        "step [µs]",
        "diagnostics [µs]",
        "step+diag [µs]",
        f"step < {TARGET_STEP_US:g} µs",
    ]
    note = (
        f"best of {repeats} x {steps} steps of GeneralizedAlpha.step (dt 1e-4, rho_inf 0.9, from rest); "
        "diagnostics = probe_state per step (what probe recording adds)."
    )
    texts.append(
        table(
            "Per-step cost vs number of modes (default mesh P2 [20,2])",
            headers,
            [fmt(r, "P2 [20,2]") for r in by_modes],
            note + f"\ntarget time loop < {TARGET_STEP_US:g} µs/step for up to 10 modes: {verdict(ok)}",
        )
    )
    texts.append(
        table(
            "Per-step cost vs mesh size (6 modes): the mesh does not enter the time loop",
            headers,
            [fmt(r, r["mesh"]) for r in by_mesh],
            note,
        )
    )
    rows = [
        [
            r["modes"],
            f"{r['step_us'] + r['diagnostics_us']:.1f}",
            f"{t['step_us'] + t['diagnostics_us']:.1f}",
            f"{(t['step_us'] + t['diagnostics_us']) / (r['step_us'] + r['diagnostics_us']):.1f}",
        ]
        for r, t in zip(by_modes, by_tree)
    ]
    texts.append(
        table(
            "Fast path: the single link on SwingingLink vs the one-body Tree"
            " (same equations, tests/coupling/test_fast_path.py)",
            ["modes", "SwingingLink step+probes [µs]", "Tree step+probes [µs]", "Tree / SwingingLink"],
            rows,
            note,
        )
    )
    return {
        "by_modes": by_modes,
        "by_mesh": by_mesh,
        "by_modes_tree": by_tree,
        "target_step_us": TARGET_STEP_US,
        "meets_target": ok,
    }, texts


# -- 3. work-precision ---------------------------------------------------------------------
def work_precision(cfg: dict, repeats: int) -> tuple[dict, list[str], dict]:
    print("== 3. speed against error ==", flush=True)
    texts, curves = [], {}
    base = NO_FILES + cfg["t_end"]

    # Mesh sweep (6 modes, dt 1e-4).
    def mesh_run(order, div):
        return run_scene([*base, f"bodies.0.mesh.order={order}", f"bodies.0.mesh.divisions={list(div)}"], repeats)

    ref_order, ref_div = cfg["mesh_ref"]
    ref = mesh_run(ref_order, ref_div)
    ref_label = mesh_label(ref_order, ref_div)
    mesh_rows = []
    for order, div, note in cfg["meshes"]:
        res = mesh_run(order, div)
        label = mesh_label(order, div) + (f" ({note})" if note else "")
        mesh_rows.append(metrics(res, ref, label, order=order, divisions=list(div)))
        curves[label] = (res["t"], res["tip_uy"])
    curves[ref_label + " (reference)"] = (ref["t"], ref["tip_uy"])
    mesh_ref = metrics(ref, ref, ref_label + " (ref)", order=ref_order, divisions=list(ref_div))
    texts.append(
        wp_table("Work-precision: mesh (6 modes, dt 1e-4)", mesh_rows, mesh_ref, f"{ref_label}, same modes and dt")
    )

    def sweep(title, field, values, reference, label, note, tag):
        """One parameter swept on the default scene, against a run at ``reference``."""
        ref_run = run_scene([*base, f"{field}={reference!r}"], repeats)
        rows = [metrics(run_scene([*base, f"{field}={v!r}"], repeats), ref_run, label(v), **{tag: v}) for v in values]
        ref_row = metrics(ref_run, ref_run, label(reference) + " (ref)", **{tag: reference})
        texts.append(wp_table(title, rows, ref_row, note))
        return rows, ref_row

    modes_rows, modes_ref = sweep(
        "Work-precision: modes (default mesh P2 [20,2], dt 1e-4)",
        "bodies.0.modes.count",
        cfg["modes"],
        cfg["modes_ref"],
        lambda n: f"{n} modes",
        f"{cfg['modes_ref']} modes, same mesh and dt",
        "n",
    )
    dt_rows, dt_ref = sweep(
        "Work-precision: time step (default mesh P2 [20,2], 6 modes)",
        "simulation.dt",
        cfg["dts"],
        cfg["dt_ref"],
        lambda dt: f"dt {dt:g}",
        f"dt {cfg['dt_ref']:g}, same mesh and modes",
        "dt_value",
    )
    result = {
        "mesh": {"rows": mesh_rows, "reference": mesh_ref},
        "modes": {"rows": modes_rows, "reference": modes_ref},
        "dt": {"rows": dt_rows, "reference": dt_ref},
        "t_end": float(ref["t"][-1]),
        "repeats": repeats,
    }
    return result, texts, curves


def plot_work_precision(wp: dict, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(8, 5.5))
    styles = {
        "mesh": ("o", "C0", "mesh (6 modes, dt 1e-4)"),
        "modes": ("s", "C1", "modes (P2 [20,2], dt 1e-4)"),
        "dt": ("^", "C2", "time step (P2 [20,2], 6 modes)"),
    }
    floor = 1e-12
    for key, (marker, color, name) in styles.items():
        rows = wp[key]["rows"]
        x = [r["wall_seconds"]["total"] for r in rows]
        y = [max(r["error_tip_uy"], floor) for r in rows]
        ref = wp[key]["reference"]["label"].removesuffix(" (ref)")
        ax.loglog(x, y, marker=marker, color=color, linestyle="-", label=f"{name}; ref {ref}")
        for i, (xi, yi, r) in enumerate(zip(x, y, rows)):  # alternate sides: clustered points
            right = i % 2 == 0
            ax.annotate(
                r["label"],
                (xi, yi),
                textcoords="offset points",
                xytext=(6, 3) if right else (-6, -9),
                ha="left" if right else "right",
                fontsize=7,
                color=color,
            )
    ax.set_xlabel("wall time of run(), total [s]")
    ax.set_ylabel("max_t |tip_uy − ref| / max_t |ref|")
    ax.set_title(f"flexcreep work-precision: paper arm, t_end = {wp['t_end']:g} s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_tip(curves: dict, keys: list[str], path: Path) -> None:
    ref_key = next(k for k in curves if k.endswith("(reference)"))
    t_ref, y_ref = curves[ref_key]
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    for key in [*keys, ref_key]:
        t, y = curves[key]
        style = {"linestyle": "--", "color": "k", "linewidth": 1.0} if key == ref_key else {"linewidth": 1.3}
        ax.plot(t, 1e3 * y, label=key, **style)
        if key != ref_key:
            ax2.plot(t, 1e3 * (y - np.interp(t, t_ref, y_ref)), label=key, linewidth=1.1)
    ax.set_ylabel("tip_uy [mm] (body frame)")
    ax.set_title("Tip transverse deflection: the paper's 20 P1 triangles vs the default mesh vs reference")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax2.set_ylabel("tip_uy − reference [mm]")
    ax2.set_xlabel("t [s]")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


# -- 4. the compiled time step -------------------------------------------------------------
def compiled_step(modes: tuple, steps: int, repeats: int) -> tuple[dict, list[str]]:
    """The single link's step with the Python path (SwingingLink, GeneralizedAlpha.step) and the
    compiled kernel (CompiledLink): bare, with probe_state, in ``run()`` and from the shell."""
    print("== 4. the compiled time step ==", flush=True)
    texts = []
    plan = build(load(None, NO_FILES))
    body = build_body(plan.bodies[0], COMM, Timer())
    bare = {
        n: {name: loop_cost(body, plan, n, steps, repeats, link=cls) for name, cls in KERNELS.items()} for n in modes
    }
    rows = [
        [
            n,
            f"{r['python']['step_us']:.1f}",
            f"{r['compiled']['step_us']:.1f}",
            f"{r['python']['step_and_probes_us']:.1f}",
            f"{r['compiled']['step_and_probes_us']:.1f}",
            f"{r['python']['step_and_probes_us'] / r['compiled']['step_and_probes_us']:.1f}",
        ]
        for n, r in bare.items()
    ]
    texts.append(
        table(
            "Bare step: GeneralizedAlpha.step on the paper arm's link, Python path vs compiled kernel",
            ["modes", "Python step [µs]", "compiled [µs]", "Python step+probes [µs]", "compiled [µs]", "speed-up"],
            rows,
            f"best of {repeats} x {steps} steps (dt 1e-4, from rest); +probes: probe_state of each new state, "
            "as the run records it (the kernel computes the joint loads and energies with its step).",
        )
    )

    # The user's step: the whole loop of run() (probe recording included, XDMF and plots off).
    in_run = {}
    for n in modes:
        for name in KERNELS:
            with time_loop_cpu() as cpu:
                res = run_scene([*NO_FILES, f"bodies.0.modes.count={n}", f"simulation.kernel={name}"], repeats)
            steps_done = res["summary"]["steps"]
            in_run[(n, name)] = {"wall": res["summary"]["microseconds_per_step"], "cpu": 1e6 * min(cpu) / steps_done}
    ok = {
        clock: all(in_run[(n, "compiled")][clock] <= TARGET_KERNEL_US for n in modes if n <= 10)
        for clock in ("wall", "cpu")
    }

    def row(n):
        python, kernel = in_run[(n, "python")], in_run[(n, "compiled")]
        times = [f"{r[clock]:.1f}" for clock in ("wall", "cpu") for r in (python, kernel)]
        met = " / ".join(verdict(kernel[clock] <= TARGET_KERNEL_US) for clock in ("wall", "cpu"))
        return [n, *times, f"{python['cpu'] / kernel['cpu']:.1f}", met]

    texts.append(
        table(
            "The user's step: µs/step of run()'s time loop, probe recording included (XDMF and plots off)",
            [
                "modes",
                "Python wall [µs]",
                "compiled wall [µs]",
                "Python CPU [µs]",
                "compiled CPU [µs]",
                "speed-up (CPU)",
                f"≤ {TARGET_KERNEL_US:g} µs (wall / CPU)",
            ],
            [row(n) for n in modes],
            f"default scene, 2000 steps, best of {repeats} runs; wall: summary.json microseconds_per_step; CPU: "
            "process time of the time loop (coupling.run._time_loop), what other jobs on the machine inflate least\n"
            f"target ≤ {TARGET_KERNEL_US:g} µs/step incl. probe recording up to 10 modes: wall {verdict(ok['wall'])}, "
            f"CPU {verdict(ok['cpu'])} (wall = CPU on an idle machine)",
        )
    )

    # Start-up from the shell (XDMF and plots on, as a user runs it): the kernels come from
    # numba's on-disk cache, which scripts/setup.sh fills; an empty cache compiles them once.
    with tempfile.TemporaryDirectory(prefix="flexcreep-bench-numba-") as empty:
        cold = cli_run(NUMBA_CACHE_DIR=empty)
    starts = {
        "Python path": cli_run("--set", "simulation.kernel=python"),
        "compiled, numba cache empty (no set-up warm-up)": cold,
        "compiled, cache warm (as after set-up): a run": cli_run(),
        "compiled, cache warm: the next run": cli_run(),
    }
    texts.append(
        table(
            "Start-up: `python -m flexcreep.cli run --out DIR --quiet` (default scene) as a subprocess",
            ["run", "kernel", "wall [s]", "CPU [s]", "run total [s]", "µs/step"],
            [
                [
                    name,
                    r["kernel"],
                    f"{r['wall_seconds']:.2f}",
                    f"{r['cpu_seconds']:.2f}",
                    f"{r['run_total_seconds']:.2f}",
                    f"{r['microseconds_per_step']:.1f}",
                ]
                for name, r in starts.items()
            ],
            "wall, CPU: the whole command (Python start-up, imports incl. numba's, kernels loaded or compiled, "
            "the run, its files); run total and µs/step: its summary.json; one run each",
        )
    )
    result = {
        "bare": {str(n): r for n, r in bare.items()},
        "in_run_microseconds_per_step": {f"{n} modes, {name}": v for (n, name), v in in_run.items()},
        "start_up": starts,
        "target_microseconds_per_step": TARGET_KERNEL_US,
        "meets_target": ok["wall"],
        "meets_target_cpu": ok["cpu"],
    }
    return result, texts


# -- main ----------------------------------------------------------------------------------
def machine() -> dict:
    import dolfinx
    from petsc4py import PETSc

    try:
        commit = (
            subprocess.run(
                ["git", "-C", str(ROOT), "describe", "--always", "--dirty"], capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or None
        )
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {
        "git": commit,
        "platform": platform.platform(),
        "python": sys.version.split()[0],
        "cpus": os.cpu_count(),
        "numpy": np.__version__,
        "dolfinx": dolfinx.__version__,
        "petsc": ".".join(map(str, PETSc.Sys.getVersion())),
        "mpi_ranks": COMM.size,
        "loadavg_start": list(os.getloadavg()),
    }


def bench_args(description: str, argv, quick_help: str):
    """The --out/--quick command line every benchmark takes; returns (args, out folder)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", default="bench-out", help="output folder (default: bench-out)")
    p.add_argument("--quick", action="store_true", help=quick_help)
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return args, out


def banner(name: str, quick: bool) -> tuple[dict, float]:
    """Print the machine line of a benchmark; returns (machine info, start time)."""
    info = machine()
    print(
        f"flexcreep {name} benchmark ({'quick' if quick else 'full'}, {info['git']}): {info['platform']}, "
        f"{info['cpus']} CPUs, Python {info['python']}, dolfinx {info['dolfinx']}, PETSc {info['petsc']}, "
        f"load average {info['loadavg_start'][0]:.2f}\n",
        flush=True,
    )
    return info, time.perf_counter()


def finish(out: Path, json_name: str, files: list[str], payload: dict, info: dict, t_start: float) -> int:
    """Write the benchmark's JSON (machine, time, payload, files) and print what was written."""
    info["loadavg_end"] = list(os.getloadavg())
    elapsed = time.perf_counter() - t_start
    files = [str(out / json_name), *files]
    (out / json_name).write_text(
        json.dumps({"machine": info, "benchmark_seconds": elapsed, **payload, "files": files}, indent=2)
    )
    print(f"wrote {', '.join(files)} in {elapsed:.1f} s (load average {info['loadavg_end'][0]:.2f} at the end)")
    return 0


def main(argv=None) -> int:
    args, out = bench_args(__doc__.splitlines()[0], argv, "small sweeps, short runs (a smoke run)")
    if args.quick:
        cfg = {
            "e2e_repeats": 1,
            "step_modes": (2, 6, 10),
            "step_meshes": [(2, (20, 2)), (2, (40, 4))],
            "steps": 500,
            "step_repeats": 1,
            "wp_repeats": 1,
            "t_end": ["simulation.t_end=0.05"],
            "meshes": [(1, (10, 1), "paper"), (2, (20, 2), "default")],
            "mesh_ref": (2, (40, 4)),
            "modes": (2, 6),
            "modes_ref": 10,
            "dts": (2e-4, 1e-4),
            "dt_ref": 5e-5,
        }
    else:
        cfg = {
            "e2e_repeats": 3,
            "step_modes": (2, 4, 6, 8, 10),
            "step_meshes": [(1, (10, 1)), (2, (20, 2)), (2, (80, 8))],
            "steps": 3000,
            "step_repeats": 3,
            "wp_repeats": 3,
            "t_end": [],
            "meshes": [
                (1, (10, 1), "paper"),
                (1, (20, 2), ""),
                (1, (40, 4), ""),
                (2, (10, 1), ""),
                (2, (20, 2), "default"),
                (2, (40, 4), ""),
            ],
            "mesh_ref": (2, (80, 8)),
            "modes": (1, 2, 4, 6, 10),
            "modes_ref": 16,
            "dts": (4e-4, 2e-4, 1e-4, 5e-5),
            "dt_ref": 1.25e-5,
        }
    info, t_start = banner("core", args.quick)
    e2e, t1 = end_to_end(out, cfg["e2e_repeats"])
    steps, t2 = per_step(cfg["step_modes"], cfg["step_meshes"], cfg["steps"], cfg["step_repeats"])
    wp, t3, curves = work_precision(cfg, cfg["wp_repeats"])
    kernel, t4 = compiled_step(cfg["step_modes"], cfg["steps"], cfg["step_repeats"])

    plot_work_precision(wp, out / "work_precision.png")
    paper = next(k for k in curves if k.endswith("(paper)"))
    default = next(k for k in curves if k.endswith("(default)"))
    plot_tip(curves, [paper, default], out / "tip_deflection.png")

    print(
        f"targets: default scene total < {TARGET_TOTAL_S:g} s: {verdict(e2e['meets_target'])}; "
        f"time loop < {TARGET_STEP_US:g} µs/step up to 10 modes: {verdict(steps['meets_target'])}; "
        f"compiled step in run() ≤ {TARGET_KERNEL_US:g} µs up to 10 modes: {verdict(kernel['meets_target'])}"
    )
    payload = {
        "mode": "quick" if args.quick else "full",
        "end_to_end": e2e,
        "per_step": steps,
        "work_precision": wp,
        "compiled_step": kernel,
        "tables": t1 + t2 + t3 + t4,
    }
    return finish(
        out, "core.json", [str(out / "work_precision.png"), str(out / "tip_deflection.png")], payload, info, t_start
    )


if __name__ == "__main__":
    sys.exit(main())
