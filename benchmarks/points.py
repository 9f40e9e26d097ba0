#!/usr/bin/env python
"""flexcreep point-update benchmark: material updates per second at quadrature points.

    python benchmarks/points.py [--out bench-out] [--quick]

A benchmark, not a test: it prints a table of point updates per second and writes
``<out>/points.json``. See benchmarks/README.md ("Fast point updates").

Each row times one point update (stress, state and consistent tangent) on N points (1e4 and
1e5) in a stress layout, steel (E = 200 GPa, ν = 0.3, σ_y0 = 250 MPa) unless stated:

* plasticity (materials.plasticity.strain_update from random strain increments of up to
  about 3 yield strains on random stressed states, ≈ 60 % of the points plastic): von Mises
  with mixed linear hardening (isotropic 2 GPa, kinematic 1 GPa), Tresca with linear
  isotropic hardening, creep with plasticity (Norton, n = 5, a step of 1 h);
* creep (materials.material.CreepState.update, one step [1 h, 2 h] from a virgin state at
  random strains of up to 2 yield strains): Norton, Bailey–Norton time hardening (the power
  law), Garofalo, and Norton as dynamic creep (k = 0.8);
* nonlinear elasticity (materials.nonlinear_elastic.ElasticMaterial.update at random strains
  of up to 3e-3): power, Ramberg–Osgood, an expression law;
* matrix creep of a composite (materials.matrix_creep.MatrixCreepState.update, a carbon/PEEK
  ply at 30°, Sun & Chen's potential, Norton 1e-30 Pa⁻³/s, n = 3, one step of 1e3 s at strains of up to 3e-3:
  creep strains of a few per cent of the elastic ones).

Layouts: "3d" (6 components), "plane_strain" (4) and "plane_stress" (3), where the update
offers them. The best of several repeats, in CPU time of the process (time.process_time:
per core, what a loaded machine distorts least) and in wall clock; the issue's target is
1e6 updates per second per core (PASS/MISS on the CPU rate). Every case is run once before
the timing (a warm call: caches of compiled expressions and layouts), and that first call's
time is reported too. The numba kernels (materials/compiled.py, the Tresca return) are
imported before any timing: the import's time (loading numba and the kernels from numba's
cache, or compiling them where the cache is cold) is printed and written apart.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # run from a checkout without installing

import numpy as np  # noqa: E402

from benchmarks.core import banner, bench_args, finish, table  # noqa: E402
from flexcreep.expressions import parse  # noqa: E402
from flexcreep.materials.creep import BaileyNortonTime, Garofalo, Norton  # noqa: E402
from flexcreep.materials.elastic import IsotropicElastic  # noqa: E402
from flexcreep.materials.material import CreepState  # noqa: E402
from flexcreep.materials.matrix_creep import MatrixCreepState, sun_chen_potential  # noqa: E402
from flexcreep.materials.nonlinear_elastic import ElasticMaterial, NonlinearElastic  # noqa: E402
from flexcreep.materials.orthotropic import OrthotropicElastic  # noqa: E402
from flexcreep.materials.plasticity import Hardening, strain_update  # noqa: E402

E, NU, SY = 200e9, 0.3, 250e6
G, K = E / (2 * (1 + NU)), E / (3 * (1 - 2 * NU))
TARGET = 1e6
SIZES = (10_000, 100_000)
NCOMP = {"3d": 6, "plane_strain": 4, "plane_stress": 3}
STEEL = IsotropicElastic(E, NU, 7850.0)
PLY = OrthotropicElastic(1.81e11, 1.03e10, 1.03e10, 0.28, 0.28, 0.4, 7.17e9, 7.17e9, 3.68e9, 1600.0)
NORTON = Norton(A=1e-50, n=5.0)  # 1e-8 /s at 250 MPa

Update = Callable[[], object]


def random_strains(n: int, layout: str, size: float, seed: int = 0) -> np.ndarray:
    """Random strains (engineering shears) of the layout's components, of magnitude ≈ size."""
    rng = np.random.default_rng(seed)
    return size * rng.uniform(-1.0, 1.0, (n, NCOMP[layout]))


def plastic_case(criterion: str, hardening: Hardening, creep: bool) -> Callable[[int, str], Update]:
    def make(n: int, layout: str) -> Update:
        full = 4 if layout != "3d" else 6
        rng = np.random.default_rng(1)
        stress_n = 0.5 * SY * rng.uniform(-1.0, 1.0, (n, full))
        if layout == "plane_stress":
            stress_n[:, 2] = 0.0
        beta = np.zeros((n, full))
        if hardening.kinematic:
            beta[:, :3] = 0.05 * SY * rng.uniform(-1.0, 1.0, (n, 3))
            beta[:, :3] -= beta[:, :3].mean(axis=1, keepdims=True)
        deps = random_strains(n, layout, 3.0 * SY / E)
        p_n = np.full(n, 1e-3)
        extra = {"creep": (NORTON, np.zeros(n), 0.0, 3600.0)} if creep else {}

        def update() -> object:
            r = strain_update(stress_n, deps, p_n, beta, G, K, hardening, layout, criterion=criterion, **extra)
            return float(np.mean(r.yielding))

        return update

    return make


def creep_case(law, k: float = 1.0) -> Callable[[int, str], Update]:
    def make(n: int, layout: str) -> Update:
        state = CreepState(STEEL, law, n, layout, k=k)
        eps = random_strains(n, layout, 2.0 * SY / E)

        def update() -> object:
            state.update(eps, None, 3600.0, 7200.0)
            return float(np.mean(state.trial.p > 0.0))

        return update

    return make


def elastic_case(law: NonlinearElastic) -> Callable[[int, str], Update]:
    def make(n: int, layout: str) -> Update:
        material = ElasticMaterial(law, n, layout)
        eps = random_strains(n, layout, 3e-3)

        def update() -> object:
            material.update(eps, None, 0.0, 0.0)
            return None

        return update

    return make


def matrix_creep_case(n: int, layout: str) -> Update:
    state = MatrixCreepState(PLY.rotated(30.0), Norton(1e-30, 3.0), n, layout, sun_chen_potential(1.5))
    eps = random_strains(n, layout, 3e-3)

    def update() -> object:
        state.update(eps, None, 0.0, 1e3)
        return float(np.mean(state.trial.p > 0.0))

    return update


def cases() -> dict[str, tuple[Callable[[int, str], Update], tuple[str, ...]]]:
    """Name → (make(n, layout) → update(), the layouts it runs in)."""
    mixed, isotropic = Hardening(SY, isotropic=2e9, kinematic=1e9), Hardening(SY, isotropic=2e9)
    all3 = ("3d", "plane_strain", "plane_stress")
    return {
        "von Mises (mixed hardening)": (plastic_case("von_mises", mixed, False), all3),
        "Tresca (isotropic)": (plastic_case("tresca", isotropic, False), all3),
        "creep + plasticity (Norton)": (plastic_case("von_mises", isotropic, True), all3),
        "creep Norton": (creep_case(NORTON), all3),
        "creep Bailey–Norton (time)": (creep_case(BaileyNortonTime(A=1e-44, m=4.0, n=0.5)), all3),
        "creep Garofalo": (creep_case(Garofalo(C_t=1e-40, q=4.0, r=1e-4, C_s=1e-50, n=5.0)), all3),
        "dynamic creep Norton (k = 0.8)": (creep_case(NORTON, k=0.8), all3),
        "elastic power": (elastic_case(NonlinearElastic(E, NU, "power", strain_ref=2e-3, n=0.3)), all3),
        "elastic Ramberg–Osgood": (
            elastic_case(NonlinearElastic(E, NU, "ramberg_osgood", sigma0=SY, a=0.4, n=8.0)),
            all3,
        ),
        "elastic expression": (
            elastic_case(NonlinearElastic(E, NU, "expression", secant=parse("1/(1 + ebar/0.002)", "h", ["ebar"]))),
            all3,
        ),
        "matrix creep (ply at 30°)": (matrix_creep_case, ("3d", "plane_stress")),
    }


def measure(update: Update, n: int, repeats: int) -> dict:
    c0, w0 = time.process_time(), time.perf_counter()
    active = update()  # warm: compiled expressions, layouts
    first_cpu, first_wall = time.process_time() - c0, time.perf_counter() - w0
    cpu = wall = np.inf
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        update()
        cpu, wall = min(cpu, time.process_time() - c0), min(wall, time.perf_counter() - w0)
    return {
        "points": n,
        "cpu_seconds": cpu,
        "wall_seconds": wall,
        "first_call_cpu_seconds": first_cpu,
        "first_call_wall_seconds": first_wall,
        "points_per_cpu_second": n / cpu,
        "points_per_second": n / wall,
        "inelastic_fraction": active,
        "pass": bool(n / cpu >= TARGET),
    }


def main(argv=None) -> int:
    args, out = bench_args(__doc__.splitlines()[0], argv, "fewer repeats, 1e4 points only")
    info, t_start = banner("point-update", args.quick)
    c0, w0 = time.process_time(), time.perf_counter()
    import flexcreep.materials.compiled  # noqa: F401  (numba and the kernels, timed apart)

    kernels = {"cpu_seconds": time.process_time() - c0, "wall_seconds": time.perf_counter() - w0}
    print(
        f"numba point kernels imported (loaded or compiled) in {kernels['cpu_seconds']:.2f} s CPU, "
        f"{kernels['wall_seconds']:.2f} s wall: not in the timings below\n",
        flush=True,
    )
    repeats = 2 if args.quick else 5
    sizes = SIZES[:1] if args.quick else SIZES
    results, rows = [], []
    for name, (make, layouts) in cases().items():
        for layout in layouts:
            for n in sizes:
                r = {"case": name, "layout": layout, **measure(make(n, layout), n, repeats)}
                results.append(r)
                print(f"  {name}, {layout}, {n}: {r['points_per_cpu_second']:.3g}/s", flush=True)
                frac = r["inelastic_fraction"]
                rows.append(
                    [
                        name,
                        layout,
                        n,
                        "–" if frac is None else f"{frac:.2f}",
                        f"{1e3 * r['cpu_seconds']:.1f}",
                        f"{r['points_per_cpu_second']:.3g}",
                        f"{r['points_per_second']:.3g}",
                        f"{1e3 * r['first_call_cpu_seconds']:.0f}",
                        "PASS" if r["pass"] else "MISS",
                    ]
                )
    text = table(
        f"Point updates per second (one core, best of {repeats})",
        [
            "update",
            "layout",
            "points",
            "inelastic",
            "CPU ms/call",
            "points/CPU s",
            "points/wall s",
            "first call CPU ms",
            "≥ 1e6/s",
        ],
        rows,
    )
    return finish(
        out,
        "points.json",
        [],
        {"results": results, "kernel_import": kernels, "target_points_per_second": TARGET, "table": text},
        info,
        t_start,
    )


if __name__ == "__main__":
    sys.exit(main())
