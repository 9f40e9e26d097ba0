#!/usr/bin/env python
"""flexcreep plasticity benchmark: the point update and the nodal solver's Newton iteration.

    python benchmarks/plasticity.py [--out bench-out] [--quick]

A benchmark, not a test: it measures, prints aligned tables and writes
``<out>/plasticity.json``. See benchmarks/README.md ("Plasticity benchmark").

1. Point updates per second of ``materials.plasticity.strain_update`` (vectorised numpy,
   one core): von Mises (radial return) and Tresca (multi-surface return in principal
   space), 3-D and plane strain, 1e4 and 1e5 points, random strain increments of up to 3
   yield strains per component (nearly every point yields: the table gives the fraction),
   perfectly plastic steel from a stress-free state; best of 5 (3 with --quick). Target (issue 11): ≥ 1e6 von Mises
   point-updates per second per core.
2. Per Newton iteration of the thick-walled cylinder (demos/thick_cylinder.toml, von Mises,
   P2, plane strain) loaded to Hill's pressures of c = 0.12, 0.14, 0.16 m, at two mesh
   sizes: wall seconds in the quadrature update (strain at the points and the return
   mapping), the assembly (∫Bᵀσ and ∫Bᵀ D_alg B) and the linear solve (MUMPS LU), each
   divided by the number of Newton corrections.
3. Modal against nodal plastic body on the short braked arm (demos/braked_arm.toml, braked to
   rest in 0.02 s from 0.025 s, 500 steps), von Mises (the demo's, Prager hardening),
   Tresca (the same modulus as isotropic hardening) and von Mises with that isotropic
   hardening (Tresca's control), each a `flexcreep run` subprocess: wall
   and CPU seconds and µs per step of the nodal body and of the modal body (2 modes) with 0,
   8, 16, 32 plastic-strain correction vectors, and the modal body's signed relative errors
   in the permanent set, the peak tip deflection and the plastic work against the nodal
   body's, on the demo's 6 × 1 mesh and on 12 × 2 (--quick: the demo's mesh, 0 and 16
   corrections).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

import numpy as np  # noqa: E402

from benchmarks.core import NO_FILES, banner, bench_args, cli_run, finish, table, verdict  # noqa: E402
from flexcreep.coupling import static_path  # noqa: E402
from flexcreep.materials import tensors  # noqa: E402
from flexcreep.materials.plasticity import Hardening, strain_update  # noqa: E402
from flexcreep.scene import schema  # noqa: E402

SCENE = ROOT / "demos" / "thick_cylinder.toml"

TARGET_RATE = 1e6  # von Mises point-updates per second per core
E, NU, SY = 200e9, 0.3, 250e6
G, K = E / (2 * (1 + NU)), E / (3 * (1 - 2 * NU))
QUICK = {
    "points": (10_000, 100_000),
    "repeats": 3,
    "meshes": ((32, 8), (64, 16)),
    "arms": ((6, 1),),
    "plastic_corrections": (0, 16),
    "criteria": ("von_mises", "tresca", "von_mises isotropic"),
}
FULL = {
    "points": (10_000, 100_000),
    "repeats": 5,
    "meshes": ((64, 32), (160, 80)),
    "arms": ((6, 1), (12, 2)),
    "plastic_corrections": (0, 8, 16, 32),
    "criteria": ("von_mises", "tresca", "von_mises isotropic"),
}
BRAKED_ARM = ROOT / "demos" / "braked_arm.toml"
#: the braked arm, short (tests/coupling/test_modal_plasticity.py's)
SHORT_BRAKE = ["parameters.Tu=0.02", "parameters.Th=0.025", "parameters.Tb=0.02", "simulation.t_end=0.05"]
SHORT_BRAKE += ["simulation.dt=1e-4", "output.checkpoint_wall=0"]
#: the braked arm's yield criterion: the demo's von Mises with Prager hardening, or Tresca with the
#: same modulus as isotropic hardening (the Tresca return has no kinematic hardening), and von Mises
#: with that isotropic hardening (which of Tresca's errors are its hardening's)
ISOTROPIC = ["bodies.0.material.plasticity.kinematic_modulus=0.0", "bodies.0.material.plasticity.isotropic_modulus=2e9"]
CRITERIA = {
    "von_mises": [],
    "tresca": ["bodies.0.material.plasticity.criterion='tresca'", *ISOTROPIC],
    "von_mises isotropic": ISOTROPIC,
}


def point_rates(cfg) -> tuple[list[dict], str]:
    rows, out = [], []
    rng = np.random.default_rng(1)
    hardening = Hardening(SY)
    for model in ("3d", "plane_strain"):
        n = tensors.ncomp(model)
        for criterion in ("von_mises", "tresca"):
            for N in cfg["points"]:
                increment = rng.uniform(-3, 3, (N, n)) * SY / E
                if model == "plane_strain":
                    increment[:, 2] = 0.0  # ε_zz = 0
                zero = np.zeros((N, n))
                best = np.inf
                for _ in range(cfg["repeats"]):
                    start = time.perf_counter()
                    r = strain_update(zero, increment, np.zeros(N), zero, G, K, hardening, model, None, criterion)
                    best = min(best, time.perf_counter() - start)
                rate = N / best
                row = {
                    "model": model,
                    "criterion": criterion,
                    "points": N,
                    "seconds": best,
                    "rate": rate,
                    "yielding": float(r.yielding.mean()),
                }
                rows.append(row)
                target = verdict(rate >= TARGET_RATE) if criterion == "von_mises" else "-"
                out.append([model, criterion, N, f"{row['yielding']:.2f}", f"{best * 1e3:.2f}", f"{rate:.3g}", target])
    text = table(
        f"Point updates (strain_update with its consistent tangent; best of {cfg['repeats']})",
        ["layout", "criterion", "points", "yielding", "ms", "updates/s", "≥ 1e6/s"],
        out,
    )
    return rows, text


def newton_costs(cfg) -> tuple[list[dict], str]:
    rows, out = [], []
    for radial, circumferential in cfg["meshes"]:
        grading = 1.03 ** (32 / radial)  # the scene's grading at 32 radial cells, the same overall at others
        mesh = [f"bodies.0.mesh.divisions=[{radial}, {circumferential}]", f"bodies.0.mesh.grading={grading!r}"]
        scene = schema.load(SCENE, mesh)
        model = static_path.scene_cylinder(scene)
        a, b = model.inner, scene["bodies"][0]["geometry"]["outer_radius"]
        k = static_path.shear_yield(model.sigma_y, "von_mises")
        levels = [static_path.hill_pressure(c, a, b, k) for c in (0.12, 0.14, 0.16)]
        dofs = model.solid.V.dofmap.index_map.size_global * model.solid.dim
        start = time.perf_counter()
        steps = model.statics.load_path(model.state, model.pressure, levels, 1e-3 * levels[0])
        total = time.perf_counter() - start
        corrections = sum(s.iterations for s in steps)
        t = model.statics.timings
        per = {k: v / corrections for k, v in t.items()}
        row = {
            "radial": radial,
            "circumferential": circumferential,
            "dofs": dofs,
            "points": model.bridge.n_points,
            "steps": len(steps),
            "corrections": corrections,
            "wall_seconds": total,
            **{f"{k}_per_iteration": v for k, v in per.items()},
        }
        rows.append(row)
        share = t["update"] / sum(t.values())
        out.append(
            [
                f"{radial} x {circumferential}",
                dofs,
                model.bridge.n_points,
                corrections,
                f"{per['update'] * 1e3:.2f}",
                f"{per['assembly'] * 1e3:.2f}",
                f"{per['solve'] * 1e3:.2f}",
                f"{share:.0%}",
                f"{total:.2f}",
            ]
        )
    text = table(
        "Thick cylinder (von Mises, P2): per Newton correction",
        ["cells", "dofs", "points", "corrections", "update ms", "assembly ms", "solve ms", "update share", "path s"],
        out,
    )
    return rows, text


def braked_arm(divisions, overrides: list[str]) -> dict:
    """One `flexcreep run` of the short braked arm: its wall time, µs/step, coordinates and
    the three compared measures."""
    sets = [*NO_FILES, *SHORT_BRAKE, f"bodies.0.mesh.divisions={list(divisions)}", *overrides]
    result = cli_run(str(BRAKED_ARM), *(a for o in sets for a in ("--set", o)))
    summary = result.pop("summary")
    zone = summary["bodies"]["link"]["plasticity"]
    return {
        **result,
        "coordinates": summary["bodies"]["link"]["modes"],
        "permanent_set": zone["permanent_set_tip_m"][1],
        "peak_tip": summary["probes"]["link_tip_uy"]["max_abs"],
        "plastic_work": zone["plastic_work_j"],
    }


def modal_against_nodal(cfg) -> tuple[list[dict], str]:
    rows, out = [], []
    measures = ("permanent_set", "peak_tip", "plastic_work")
    for criterion in cfg["criteria"]:
        for divisions in cfg["arms"]:
            nodal = braked_arm(divisions, CRITERIA[criterion])
            label = f"{divisions[0]} x {divisions[1]}"
            rows.append({"criterion": criterion, "divisions": list(divisions), "body": "nodal", **nodal})
            out.append([criterion, label, "nodal", nodal["coordinates"], f"{nodal['wall_seconds']:.1f}"])
            out[-1] += [f"{nodal['cpu_seconds']:.1f}", f"{nodal['microseconds_per_step'] / 1e3:.1f}", "-", "-", "-"]
            print(*out[-1], flush=True)  # a row as it is measured (the runs take minutes)
            for k in cfg["plastic_corrections"]:
                modal = braked_arm(
                    divisions,
                    [*CRITERIA[criterion], "bodies.0.coordinates='modal'", f"bodies.0.modes.plastic_corrections={k}"],
                )
                errors = {m: (modal[m] - nodal[m]) / abs(nodal[m]) for m in measures}
                body = f"modal, {k} corrections"
                rows.append(
                    {"criterion": criterion, "divisions": list(divisions), "body": body, **modal, "errors": errors}
                )
                out.append([criterion, label, f"modal + {k}", modal["coordinates"], f"{modal['wall_seconds']:.1f}"])
                out[-1] += [f"{modal['cpu_seconds']:.1f}", f"{modal['microseconds_per_step'] / 1e3:.1f}"]
                out[-1] += [f"{errors[m]:+.2%}" for m in measures]
                print(*out[-1], flush=True)
    headers = ["criterion", "mesh", "body", "coordinates", "wall s", "CPU s", "ms/step"]
    headers += ["set error", "peak tip error", "plastic work error"]
    text = table(
        "Short braked arm: modal (2 modes + plastic corrections) against nodal, `flexcreep run`",
        headers,
        out,
        "errors signed, (modal − nodal)/|nodal|; CPU s: the run's process (start-up included)",
    )
    return rows, text


def main(argv=None) -> int:
    args, out = bench_args(__doc__.splitlines()[0], argv, "coarser meshes, fewer repeats (a smoke run)")
    cfg = QUICK if args.quick else FULL
    info, t_start = banner("plasticity", args.quick)
    points, points_text = point_rates(cfg)
    newton, newton_text = newton_costs(cfg)
    arms, arms_text = modal_against_nodal(cfg)
    payload = {
        "mode": "quick" if args.quick else "full",
        "config": cfg,
        "target_rate": TARGET_RATE,
        "point_updates": points,
        "newton": newton,
        "modal_against_nodal": arms,
        "tables": [points_text, newton_text, arms_text],
    }
    return finish(out, "plasticity.json", [], payload, info, t_start)


if __name__ == "__main__":
    sys.exit(main())
