"""The scene schema: every TOML field flexcreep accepts, its type, default, range and doc.

One table drives validation, the defaults, ``docs/scenes.md`` (``python -m
flexcreep.scene.docs``) and the bad-value tests, so the three cannot drift apart.
Validation runs before any mesh is built; an error names the field, the value and what
is allowed.
"""

from __future__ import annotations

import copy
import difflib
import functools
import itertools
import json
import keyword
import math
import os
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

REQUIRED = object()


class SceneError(ValueError):
    """A scene that cannot run, with the offending field named."""


@dataclass(frozen=True)
class Field:
    path: str  # dotted; "bodies[]." marks a field of each body
    # "float", "int", "str", "bool", "floats", "ints", "strs", "table", "pairs" ([[x, y], ...]),
    # "site" (a facet group name or tag, or a point [x, y, z]), "exprs" (3 expressions of t or
    # numbers), "tables" (an array of tables, whose fields are listed separately)
    kind: str
    doc: str
    default: Any = REQUIRED
    choices: tuple = ()
    check: Callable[[Any], str | None] | None = None  # returns what is allowed, or None if fine
    unit: str = ""
    bad: tuple = ()  # values the tests feed in to see the error (type errors are added)
    allowed: str = ""  # human-readable form of `check` for docs/scenes.md (choices are listed as is)

    @property
    def section(self) -> str:
        return _section(self.path)


def positive(v):
    return None if v > 0 and math.isfinite(v) else "a finite value > 0"


def non_negative(v):
    return None if v >= 0 and math.isfinite(v) else "a finite value >= 0"


def in_range(lo, hi, lo_open=False, hi_open=False):
    def check(v):
        ok = (lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi)
        if ok and math.isfinite(v):
            return None
        return f"{lo} {'<' if lo_open else '<='} value {'<' if hi_open else '<='} {hi}"

    return check


def all_positive(v):
    return None if all(x > 0 for x in v) else "all entries > 0"


def increasing(v):
    ok = len(v) >= 1 and all(map(math.isfinite, v)) and all(b > a for a, b in itertools.pairwise(v))
    return None if ok else "at least one finite value, strictly increasing"


def property_table(positive: bool):
    def check(v):
        from flexcreep.materials.thermal import table_rule

        return table_rule(v, positive)

    return check


def hardening_curve_rule(v):
    ok = len(v) >= 2 and all(len(r) == 2 and all(map(math.isfinite, r)) for r in v) and v[0][0] == 0
    ok = ok and all(b[0] > a[0] and b[1] >= a[1] for a, b in itertools.pairwise(v)) and v[0][1] > 0
    return None if ok else "at least 2 rows [ε_p, σ̄], ε_p from 0 strictly increasing, σ̄ > 0 non-decreasing"


CORRECTIONS = ("attachment", "gravity", "inertial", "loads")


def correction_names(v):
    if any(x not in CORRECTIONS for x in v) or len(set(v)) != len(v):
        return f"distinct names from {', '.join(CORRECTIONS)}"
    return None


def parameter_names(v):
    from flexcreep.expressions import RESERVED

    reserved = ("t", *sorted(RESERVED))
    clash = [k for k in v if not k.isidentifier() or keyword.iskeyword(k) or k in reserved]
    if clash:
        return f"names that are identifiers other than {', '.join(reserved)} (not {clash})"
    return None if all(math.isfinite(x) for x in v.values()) else "finite numbers"


def file_name(v):
    """Names that become file names (BODY.xdmf, out/SCENE) stay inside the output folder."""
    if re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,99}", v):
        return None
    return "a file name: 1 to 100 letters, digits or _ . + -, not starting with . + or -"


def nonzero_vector(v):
    if len(v) != 3 or not math.isfinite(sum(v)) or sum(x * x for x in v) == 0:
        return "3 finite components, not all zero"


def damping_ratios(v):
    return None if v and all(math.isfinite(x) and 0 <= x < 1 for x in v) else "at least one ratio, 0 ≤ ζ < 1"


def rayleigh_pair(v):
    return None if len(v) == 2 and all(math.isfinite(x) and x >= 0 for x in v) else "[α, β], both finite and ≥ 0"


B = "bodies[]."
LOAD = B + "loads[]."
FIELDS: tuple[Field, ...] = (
    Field(
        "name",
        "str",
        "Scene name, used in outputs and summary.json (and the default output folder `out/NAME`).",
        "scene",
        check=file_name,
        bad=(3, "../x", "a b"),
        allowed="a file name: letters, digits, _ . + -",
    ),
    Field("description", "str", "Free text.", ""),
    Field(
        "gravity",
        "floats",
        "Gravity vector in the inertial frame (3 components).",
        [0.0, 0.0, 0.0],
        check=lambda v: None if len(v) == 3 and all(map(math.isfinite, v)) else "exactly 3 finite components",
        unit="m/s²",
        bad=([0.0, -9.81],),
        allowed="3 finite components",
    ),
    Field(
        "parameters",
        "table",
        "Named numbers usable in motion expressions (e.g. `A = 2.0`).",
        {},
        check=parameter_names,
        bad=({"A": "x"},),
        allowed="finite numbers; names not `t` nor a function",
    ),
    Field(
        B + "name",
        "str",
        "Body name (outputs are named after it).",
        "link",
        check=file_name,
        bad=("../x", ".hidden", "a/b", ""),
        allowed="a file name: letters, digits, _ . + -",
    ),
    Field(
        B + "geometry.kind",
        "str",
        "`rectangle`: 2-D plane link; `box`: 3-D link; `quarter_annulus`: the quarter cross-section "
        "of a thick-walled tube (a static specimen, with `[static]`): centre at the origin, `inner_radius` ≤ r ≤ "
        "`outer_radius`, 0 ≤ θ ≤ 90°, symmetry supports on its straight edges (u_y = 0 on the x axis, "
        "u_x = 0 on the y axis), the pressure of `static.pressure` on its bore.",
        "rectangle",
        choices=("rectangle", "box", "quarter_annulus"),
        bad=("beam",),
    ),
    Field(
        B + "geometry.length",
        "float",
        "Length along the body x axis (joint at x = 0); required for a rectangle or box.",
        None,
        check=positive,
        unit="m",
        bad=(0.0, -1.0),
        allowed="> 0",
    ),
    Field(
        B + "geometry.height",
        "float",
        "Height along y, in the plane of motion; required for a rectangle or box.",
        None,
        check=positive,
        unit="m",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "geometry.inner_radius",
        "float",
        "Bore radius a of a quarter annulus (required for it).",
        None,
        check=positive,
        unit="m",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "geometry.outer_radius",
        "float",
        "Outer radius b of a quarter annulus, > inner_radius (required for it).",
        None,
        check=positive,
        unit="m",
        bad=(-0.2,),
        allowed="> 0",
    ),
    Field(
        B + "geometry.thickness",
        "float",
        "Thickness along z (a 2-D link is a plate of it).",
        REQUIRED,
        check=positive,
        unit="m",
        bad=(-0.01,),
        allowed="> 0",
    ),
    Field(
        B + "mesh.order",
        "int",
        "Lagrange degree of the displacement field (the mesh itself is straight-sided and linear).",
        2,
        choices=(1, 2),
        bad=(3,),
    ),
    Field(
        B + "mesh.divisions",
        "ints",
        "Structured cells per direction (x, y[, z]); rectangles split "
        "into 2 triangles, boxes into 6 tetrahedra. One of divisions/size/file.",
        None,
        check=all_positive,
        bad=([0, 1],),
        allowed="each ≥ 1; 2 (rectangle) or 3 (box) entries",
    ),
    Field(
        B + "mesh.grading",
        "float",
        "Quarter annulus: the ratio of neighbouring radial cell widths, from the bore outwards "
        "(> 1 refines at the bore, where yield starts); 1 for other bodies.",
        1.0,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "mesh.size",
        "float",
        "Target cell size of an unstructured Gmsh mesh.",
        None,
        check=positive,
        unit="m",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "mesh.diagonal",
        "str",
        "How structured rectangles are split.",
        "right",
        choices=("right", "left", "alternate"),
        bad=("up",),
    ),
    Field(
        B + "mesh.file",
        "str",
        "A `.msh` file to read instead (physical groups: cells 1, joint "
        "facets 1, tip facets 2), relative to the scene file.",
        None,
        bad=(5,),
    ),
    Field(
        B + "material.E",
        "float",
        "Young's modulus (required unless `E_table` is given).",
        None,
        check=positive,
        unit="Pa",
        bad=(0.0, -2e11),
        allowed="> 0",
    ),
    Field(
        B + "material.E_table",
        "pairs",
        "Young's modulus as a table `[[T, E], ...]` of the "
        "temperature, linear between rows, instead of `E` (needs a temperature field; no "
        "extrapolation). The stiffness takes E(T(X, 0)), the temperature at the start of each phase "
        "(docs/theory.md); an elastic–plastic nodal body's points take E(T(X, t)) at every update.",
        None,
        check=property_table(True),
        unit="K, Pa",
        bad=([[300.0, 2e11]], [[400.0, 2e11], [300.0, 1.9e11]], [[300.0, 2e11], [400.0, 0.0]]),
        allowed="≥ 2 rows, T > 0 increasing, E > 0",
    ),
    Field(
        B + "material.nu",
        "float",
        "Poisson's ratio (required unless `orthotropic` is given).",
        None,
        check=in_range(-1.0, 0.5, lo_open=True, hi_open=True),
        bad=(0.5, -1.0),
        allowed="-1 < ν < 0.5",
    ),
    Field(
        B + "material.density",
        "float",
        "Mass density.",
        REQUIRED,
        check=positive,
        unit="kg/m³",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "material.alpha",
        "float",
        "Linear thermal expansion coefficient.",
        0.0,
        check=non_negative,
        unit="1/K",
        bad=(-1e-5,),
        allowed="≥ 0",
    ),
    Field(
        B + "material.alpha_table",
        "pairs",
        "The instantaneous expansion coefficient as a table "
        "`[[T, α], ...]`, linear between rows, instead of `alpha`: ε_th = ∫ α dT from "
        "`temperature.reference` (docs/theory.md; no extrapolation).",
        None,
        check=property_table(False),
        unit="K, 1/K",
        bad=([[300.0, 1e-5], [300.0, 2e-5]], [[300.0, -1e-5], [500.0, 1e-5]], [[300.0, 1e-5, 0.0]]),
        allowed="≥ 2 rows, T > 0 increasing, α ≥ 0",
    ),
    Field(
        B + "material.orthotropic",
        "table",
        "An orthotropic ply instead of `E`, `nu`, `alpha` (paper Eqs. 40–41, D = C⁻¹): `E1`, `E2`, `E3`, "
        "`nu12`, `nu13`, `nu23`, `G12`, `G13`, `G23` [Pa, -] along the material axes 1 (fibre), 2, 3; "
        "optional `alpha1`, `alpha2`, `alpha3` [1/K] (any sign; default 0), `angle` [degrees] of axis 1 "
        "from the body x axis towards y (default 0; the ply turns by Eq. 46) and the minor ratios `nu21`, "
        "`nu31`, `nu32`, which must then satisfy reciprocity ν_ji/E_j = ν_ij/E_i. The compliance must be "
        "positive definite. Plane stress and 3-D bodies only; no creep, `E_table` or `alpha_table`.",
        None,
        check=lambda v: orthotropic_keys(v),
        unit="Pa, 1/K, degrees",
        bad=(
            {"E1": 1.4e11},
            {
                **{k: 1e10 for k in ("E1", "E2", "E3", "G12", "G13", "G23")},
                "nu12": 0.3,
                "nu13": 0.3,
                "nu23": 0.3,
                "E4": 1.0,
            },
        ),
        allowed="the 9 constants (and the optional keys)",
    ),
    Field(
        B + "material.laminate",
        "tables",
        "A laminate of plies of the `orthotropic` material stacked through the thickness (z), an array of "
        "tables (`[[bodies.material.laminate]]`, fields below); D is the thickness-weighted mean of the "
        "plies' D (Eq. 45): for a 2-D plane-stress link the in-plane stiffness A/h of classical lamination "
        "theory. The thicknesses must sum to `geometry.thickness`. Unset: one ply.",
        None,
        check=lambda v: None if v else "at least one ply",
        bad=([],),
        allowed="tables with the fields of `bodies[].material.laminate[]`",
    ),
    Field(
        B + "material.plasticity.criterion",
        "str",
        "Elastic–plastic material (`[bodies.material.plasticity]`; nodal or modal bodies, README): `von_mises` "
        "(Huber–von Mises, paper Eq. 29) or `tresca` (Eqs. 32–34) with associated flow and the consistent "
        "tangent; `none`: elastic.",
        "none",
        choices=("none", "von_mises", "tresca"),
        bad=("mohr",),
    ),
    Field(
        B + "material.plasticity.yield_stress",
        "float",
        "Initial uniaxial yield stress σ_y0 (or give `curve`).",
        None,
        check=positive,
        unit="Pa",
        bad=(0.0, -1e6),
        allowed="> 0",
    ),
    Field(
        B + "material.plasticity.yield_stress_table",
        "pairs",
        "The initial yield stress as a table `[[T, σ_y0], ...]` of the temperature, linear between rows, "
        "instead of `yield_stress`: each point yields at σ_y0(T(X, t)) + the hardening (needs a temperature "
        "field; no extrapolation).",
        None,
        check=property_table(True),
        unit="K, Pa",
        bad=([[300.0, 2.5e8]], [[600.0, 2e8], [300.0, 2.5e8]], [[300.0, 2.5e8], [600.0, 0.0]]),
        allowed="≥ 2 rows, T > 0 increasing, σ_y0 > 0",
    ),
    Field(
        B + "material.plasticity.isotropic_modulus",
        "float",
        "Linear isotropic hardening modulus dσ_y/dε_p (0: perfectly plastic; no softening).",
        0.0,
        check=non_negative,
        unit="Pa",
        bad=(-1e9,),
        allowed="≥ 0",
    ),
    Field(
        B + "material.plasticity.kinematic_modulus",
        "float",
        "Linear kinematic (Prager) hardening modulus of the back stress; with `isotropic_modulus` or "
        "`curve`: mixed hardening. Not with `criterion = 'tresca'` (its return has isotropic hardening only).",
        0.0,
        check=non_negative,
        unit="Pa",
        bad=(-1e9,),
        allowed="≥ 0",
    ),
    Field(
        B + "material.plasticity.curve",
        "pairs",
        "A tabulated uniaxial hardening curve `[[ε_p, σ̄], ...]` instead of `isotropic_modulus`: linear "
        "between rows, perfectly plastic beyond the last; σ_y0 = σ̄(0) unless `yield_stress` is given.",
        None,
        check=lambda v: hardening_curve_rule(v),
        unit="-, Pa",
        bad=([[0.0, 3e8], [0.01, 2e8]], [[0.0, 3e8], [0.02, 3.5e8], [0.01, 4e8]], [[0.01, 3e8], [0.02, 4e8]]),
        allowed="≥ 2 rows, ε_p from 0 strictly increasing, σ̄ > 0 non-decreasing",
    ),
    Field(
        B + "material.elastic_law.law",
        "str",
        "Nonlinear elastic law σ(ε) (`[bodies.material.elastic_law]`, paper Eqs. 36–38): at the points of "
        "a nodal body, fully nonlinear; a modal body is linearised about its undeformed state (Hooke's "
        "law with the law's tangent at ε = 0, E_t and ν_t, which `explain` prints). The volume strain "
        "stays linear (bulk modulus K); the "
        "deviator's secant stiffness follows the von Mises equivalent strain ε̄ (Hencky's form "
        "σ = K tr(ε) I + 2G h e, so that σ̄(ε̄) is the law's uniaxial curve): `power` "
        "σ̄ = 3G ε̄ (1 + (ε̄/strain_ref)²)^((n−1)/2), `ramberg_osgood` "
        "ε̄ = σ̄/(3G) [1 + a (σ̄/reference_stress)^(n−1)], `linear` Hooke's law at the points (h = 1); "
        "`none`: Hooke's law through K. E and ν are the small-strain moduli; the tangent D_t = dσ/dε "
        "(Eq. 38) is sympy's derivative; `expression`: h(ε̄) given by `secant`. Isotropic, plane stress or "
        "3-D; no plasticity, creep or E_table.",
        "none",
        choices=("none", "linear", "power", "ramberg_osgood", "expression"),
        bad=("cubic",),
    ),
    Field(
        B + "material.elastic_law.secant",
        "str",
        "`expression`: the secant ratio h of the law as an expression of the von Mises equivalent "
        "strain `ebar` (σ̄ = 3G ε̄ h(ε̄); h = 1 is Hooke's law), e.g. `(1 + (ebar/1e-3)^2)^(-0.3)`. sympy "
        "differentiates it for the tangent and integrates it for the stored energy (an expression "
        "without a closed-form integral is refused); it must be positive with an increasing σ̄ on "
        "0 ≤ ε̄ ≤ 0.1 (a monotone law).",
        None,
        bad=("(1 +",),
        allowed="expression of ebar",
    ),
    Field(
        B + "material.elastic_law.strain_ref",
        "float",
        "`power`: the equivalent strain ε̄ where the curve turns from linear to σ̄ ∝ ε̄ⁿ.",
        None,
        check=positive,
        bad=(0.0, -1e-3),
        allowed="> 0",
    ),
    Field(
        B + "material.elastic_law.exponent",
        "float",
        "The law's n: `power` n > 0 (n < 1 softens, n > 1 stiffens); `ramberg_osgood` n ≥ 1.",
        None,
        check=positive,
        bad=(0.0,),
        allowed="> 0 (`ramberg_osgood`: ≥ 1)",
    ),
    Field(
        B + "material.elastic_law.reference_stress",
        "float",
        "`ramberg_osgood`: the reference stress σ0 of its curve.",
        None,
        check=positive,
        unit="Pa",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "material.elastic_law.coefficient",
        "float",
        "`ramberg_osgood`: the coefficient a of its curve (0: linear).",
        None,
        check=non_negative,
        bad=(-0.5,),
        allowed="≥ 0",
    ),
    Field(
        B + "material.stress_state",
        "str",
        "2-D bodies only (a rectangle or a quarter annulus): `plane_stress` or `plane_strain` (an "
        "elastic–plastic body's points then keep σ_zz and take the thermal strain's zz part).",
        "plane_stress",
        choices=("plane_stress", "plane_strain"),
        bad=("3d",),
    ),
    Field(
        B + "tip_mass",
        "float",
        "Point mass at the tip, smeared uniformly over the tip face.",
        0.0,
        check=non_negative,
        unit="kg",
        bad=(-10.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "temperature.kind",
        "str",
        "Temperature field of the body: `none` (no thermal strain), "
        "`uniform` (`value`), `linear` (`value` + `gradient`·X), `expression` (of x, y, z, t) or "
        "`file` (point data of mesh files, linearly interpolated in space, and in time between the "
        "`files` of a time series).",
        "none",
        choices=("none", "uniform", "linear", "expression", "file"),
        bad=("radial",),
    ),
    Field(
        B + "temperature.value",
        "float",
        "Uniform temperature, or the value at X = 0 for `linear`.",
        293.15,
        check=positive,
        unit="K",
        bad=(-10.0,),
        allowed="> 0",
    ),
    Field(
        B + "temperature.reference",
        "float",
        "Stress-free (assembly) temperature T_ref.",
        293.15,
        check=positive,
        unit="K",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "temperature.gradient",
        "floats",
        "∇T for `linear` (3 components, body frame).",
        [0.0, 0.0, 0.0],
        check=lambda v: None if len(v) == 3 and all(map(math.isfinite, v)) else "3 finite components",
        unit="K/m",
        bad=([1.0, 2.0],),
        allowed="3 finite components",
    ),
    Field(
        B + "temperature.expression",
        "str",
        "T(x, y, z, t) for `expression` (functions: sin cos exp log sqrt tanh Abs Min Max pi).",
        None,
        unit="K",
        bad=("300 + q*x",),
    ),
    Field(
        B + "temperature.file",
        "str",
        "For `file`: a mesh file meshio reads (.msh, .xdmf, .vtu, ...) "
        "whose points are in the body frame [m], relative to the scene file; steady, unless it is an "
        "XDMF time series (e.g. written by dolfinx): then its time steps, as for `files`.",
        None,
        bad=(7,),
    ),
    Field(
        B + "temperature.files",
        "strs",
        "For `file`, instead of `file`: a time series, one mesh file per entry of `times` (each as `file`).",
        None,
        check=lambda v: None if v else "at least one file",
        bad=([],),
        allowed="one file per time",
    ),
    Field(
        B + "temperature.times",
        "floats",
        "The times of `files`; T is linear in t between them and, "
        "for two files or more, they must cover both phases (0 to the longer of "
        "`creep_phase.duration` and `simulation.t_end`); one file is steady.",
        None,
        check=increasing,
        unit="s",
        bad=([2.0, 1.0], [0.0, math.nan]),
        allowed="increasing, finite",
    ),
    Field(B + "temperature.field", "str", "For `file`: the name of the scalar point data.", "temperature", bad=(1.5,)),
    Field(
        B + "temperature.thermal_shock",
        "bool",
        "Add the thermal-shock strain of Eq. 15, α (T_av − T) with T_av the body's volume-average temperature.",
        False,
        bad=("yes",),
    ),
    *(
        field
        for kind, unit, what in (
            ("strain", "", "ε0 (an eigenstrain: its load ∫Bᵀ D ε0 dV, as a thermal strain's)"),
            (
                "stress",
                "Pa",
                "σ0 (it stiffens the body by K_σ0 = ∫σ0 : (∇uᵀ∇v) dV and, unless `stress_load` = false, "
                "loads it with −∫Bᵀσ0 dV)",
            ),
        )
        for field in (
            Field(
                B + f"initial_state.{kind}",
                "floats",
                f"Uniform initial {kind} of Eq. 39, σ = D(ε − ε0) + σ0: {what}; the six tensor components "
                "xx, yy, zz, yz, xz, xy in the body frame (tensor shear; a 2-D link takes xx, yy, xy). "
                f"Give at most one of `{kind}`, `{kind}_expressions`, `{kind}_file`.",
                None,
                check=lambda v: None if len(v) == 6 and all(map(math.isfinite, v)) else "6 finite components",
                unit=unit,
                bad=([1.0, 2.0],),
                allowed="6 finite components",
            ),
            Field(
                B + f"initial_state.{kind}_expressions",
                "strs",
                f"The initial {kind} as six expressions of x, y, z [m] (body frame; order of `{kind}`).",
                None,
                check=lambda v: None if len(v) == 6 else "6 expressions",
                unit=unit,
                bad=(["x"],),
                allowed="6 expressions of x, y, z",
            ),
            Field(
                B + f"initial_state.{kind}_file",
                "str",
                f"The initial {kind} as point data of a mesh file meshio reads (.msh, .xdmf, .vtu, ...; points "
                "in the body frame [m], relative to the scene file), six components per point in the order "
                f"of `{kind}`, linearly interpolated onto the body (e.g. a residual {kind} computed elsewhere).",
                None,
                bad=(7,),
            ),
            Field(
                B + f"initial_state.{kind}_field",
                "str",
                f"For `{kind}_file`: the name of its point data.",
                f"initial_{kind}",
                bad=(1.5,),
            ),
        )
    ),
    Field(
        B + "initial_state.stress_load",
        "bool",
        "Whether σ0 loads the body with −∫Bᵀσ0 dV (its unbalanced part relaxes; zero for a "
        "self-equilibrated residual stress on traction-free surfaces). false: σ0 is held by "
        "supports outside the model (e.g. a pretension) and only stiffens. In a plastic or nonlinear "
        "elastic nodal body ε0 and σ0 act at the points, σ = σ(ε − ε0) + σ0 fully nonlinear (σ0 counts "
        "towards yield), with the same K_σ0 and, held, the supports' reaction ∫Bᵀσ0 dV. An initial state "
        "is refused with creep and in plane strain (docs/theory.md).",
        True,
        bad=("yes",),
    ),
    Field(
        B + "creep.law",
        "str",
        "Creep law (paper Eqs. 1–6): `none`, `norton` (ε̇ = A σⁿ), "
        "`bailey_norton_time` (ε = A σᵐ tⁿ, Eq. 5), `bailey_norton_strain` (Eq. 6), `andrade` "
        "(ε = ε0[(1 + β t^⅓) e^{κt} − 1], ε0 = σ/E, Eq. 2), `garofalo` (ε = C_t σ^q (1 − e^{−rt}) "
        "+ C_s σⁿ t, Eq. 3) or `expression` (ε̇ = β(sigma, p, t, T), Eq. 1). Multiaxial through "
        "the von Mises stress and the Prandtl–Reuss direction; in an orthotropic body (`material.orthotropic`) "
        "the law is the matrix's, of Sun & Chen's equivalent stress (`creep.a66`).",
        "none",
        choices=("none", "norton", "bailey_norton_time", "bailey_norton_strain", "andrade", "garofalo", "expression"),
        bad=("power",),
    ),
    Field(
        B + "creep.A",
        "float",
        "Coefficient A of Norton / Bailey–Norton (stress in Pa, time in s).",
        None,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "creep.m", "float", "Stress exponent m of Bailey–Norton.", None, check=positive, bad=(-1.0,), allowed="> 0"
    ),
    Field(
        B + "creep.n",
        "float",
        "Exponent n: Norton/Garofalo stress exponent, Bailey–Norton time exponent.",
        None,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "creep.beta",
        "float",
        "Andrade's transient coefficient β.",
        None,
        check=non_negative,
        unit="s^-1/3",
        bad=(-1e-6,),
        allowed="≥ 0",
    ),
    Field(
        B + "creep.kappa",
        "float",
        "Andrade's steady coefficient κ.",
        None,
        check=non_negative,
        unit="1/s",
        bad=(-1e-6,),
        allowed="≥ 0",
    ),
    Field(
        B + "creep.C_t",
        "float",
        "Garofalo transient amplitude C_t (ε_t = C_t σ^q).",
        None,
        check=non_negative,
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "creep.q", "float", "Garofalo transient stress exponent q.", None, check=positive, bad=(0.0,), allowed="> 0"
    ),
    Field(
        B + "creep.r",
        "float",
        "Garofalo transient rate r.",
        None,
        check=positive,
        unit="1/s",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "creep.C_s",
        "float",
        "Garofalo steady coefficient C_s (ε̇_s = C_s σⁿ).",
        None,
        check=non_negative,
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "creep.expression",
        "str",
        "ε̇_c = β(sigma, p, t, T) for `expression` (sigma: von Mises "
        "[Pa], p: equivalent creep strain, t [s], T [K]; [parameters] names allowed).",
        None,
        unit="1/s",
        bad=("sigma**",),
    ),
    Field(
        B + "creep.a66",
        "float",
        "Matrix creep of an orthotropic ply or laminate (`material.orthotropic`; required there with a "
        "creep law, refused elsewhere): Sun & Chen's shear coefficient a66 of the equivalent stress "
        "σ̄² = 3/2 (σ22² + 2 a66 σ12²) (plane stress; 3-D: 3/2 [(σ22 − σ33)² + 4σ23² + 2 a66 (σ12² + "
        "σ13²)]) in the ply axes, which leaves the fibre stress out: the fibres stay elastic, the "
        "law's `sigma` is σ̄ and each ply creeps along ∂σ̄/∂σ (docs/theory.md). 1.5 fits AS4/PEEK "
        "(Sun & Chen 1989).",
        None,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "creep.k",
        "float",
        "The paper's dynamic-creep coefficient k: the creep strain is k times the law's (docs/theory.md).",
        1.0,
        check=in_range(0.5, 1.0, lo_open=True),
        bad=(0.5, 1.2),
        allowed="0.5 < k ≤ 1",
    ),
    Field(
        B + "creep.during_dynamics",
        "bool",
        "Let the creep strain keep evolving during the dynamic "
        "phase (updated after every time step from the modal strain; docs/theory.md). Without a "
        "creep phase it starts from the elastic state at θ(0). A von Mises plastic nodal body creeps "
        "at its points within each step, in the plastic update (one local solve; README); an "
        "elastic nodal body creeps (and damages) at its points within each step, its creep state "
        "being its internal force (implicit: no lagged load, no refresh limit).",
        False,
        bad=("yes",),
    ),
    Field(
        B + "creep.activation_energy",
        "float",
        "Arrhenius factor exp(−Q/RT) on the creep rate (needs a temperature field); 0: none.",
        0.0,
        check=non_negative,
        unit="J/mol",
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "creep.units",
        "str",
        "Units of the creep and damage coefficients: `SI` (stress in Pa, time in s) or `MPa_h` "
        "(MPa and hours, as creep data are often published): then `creep.A` of `norton` "
        "[MPa^-n h^-1] and `creep.damage.B` [MPa^-χ h^-1] are converted exactly, c_SI = c · "
        "(10⁶)^-exponent / 3600 (other laws take SI only).",
        "SI",
        choices=("SI", "MPa_h"),
        bad=("mpa",),
    ),
    Field(
        B + "creep.damage.B",
        "float",
        "Kachanov–Rabotnov creep damage ω̇ = B σ_r^χ / (1 − ω)^φ with the creep (materials.damage): "
        "the stress is (1 − ω) D ε_e and the creep is driven by σ/(1 − ω); under a constant uniaxial "
        "σ the rupture time is t_r = 1/((φ + 1) B σ^χ). Damage acts in the creep phase "
        "(`creep_phase.duration`); the modal body is refreshed as its stiffness degrades and the "
        "dynamic phase swings the degraded arm. With `creep.during_dynamics` it grows on in the "
        "dynamics too, carried by the lagged creep load on the modes of the last refresh (no refresh "
        "there; the run stops once ω has grown by more than `refresh`). A nodal body "
        "(`coordinates = 'nodal'`, elastic) takes (1 − ω) D at its points directly, in the creep "
        "phase and, implicit in each step, in the dynamics. Unset: no damage.",
        None,
        check=non_negative,
        unit="Pa^-χ s^-1",
        bad=(-1e-30,),
        allowed="≥ 0",
    ),
    Field(
        B + "creep.damage.chi",
        "float",
        "Damage stress exponent χ.",
        None,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        B + "creep.damage.phi",
        "float",
        "Damage exponent φ of (1 − ω).",
        None,
        check=lambda v: None if v > -1 and math.isfinite(v) else "a finite value > -1",
        bad=(-1.0,),
        allowed="> −1",
    ),
    Field(
        B + "creep.damage.rupture_stress",
        "str",
        "The rupture stress σ_r: `von_mises` σ_e, `max_principal` σ1 or `hayhurst` α σ1 + β σ_e + "
        "(1 − α − β) 3σ_m (nominal stresses; compressive σ_r does not damage).",
        "von_mises",
        choices=("von_mises", "max_principal", "hayhurst"),
        bad=("tresca",),
    ),
    Field(
        B + "creep.damage.alpha",
        "float",
        "Hayhurst's weight α of σ1 (α + β ≤ 1).",
        0.0,
        check=in_range(0.0, 1.0),
        bad=(-0.1,),
        allowed="0 ≤ α ≤ 1",
    ),
    Field(
        B + "creep.damage.beta",
        "float",
        "Hayhurst's weight β of σ_e (α + β ≤ 1).",
        1.0,
        check=in_range(0.0, 1.0),
        bad=(1.5,),
        allowed="0 ≤ β ≤ 1",
    ),
    Field(
        B + "creep.damage.critical",
        "float",
        "Critical damage ω_c at which a point has failed.",
        0.9,
        check=in_range(0.0, 1.0, lo_open=True, hi_open=True),
        bad=(0.0, 1.0),
        allowed="0 < ω_c < 1",
    ),
    Field(
        B + "creep.damage.on_rupture",
        "str",
        "What a failed point does: `stop` ends the run as `ruptured` with a rupture report (the "
        "phase, the step, the points, σ_r), in the creep phase or the dynamics; `residual` keeps it "
        "at the stiffness fraction `residual` and goes on.",
        "stop",
        choices=("stop", "residual"),
        bad=("continue",),
    ),
    Field(
        B + "creep.damage.residual",
        "float",
        'With `on_rupture = "residual"`: the stiffness fraction 1 − ω a failed point keeps '
        "(0 < residual ≤ 1 − ω_c; unset: 1 − ω_c).",
        None,
        check=in_range(0.0, 1.0, lo_open=True),
        bad=(0.0,),
        allowed="0 < residual ≤ 1 − ω_c",
    ),
    Field(
        B + "creep.damage.refresh",
        "float",
        "Refresh the modal body (K with (1 − ω) D, its modes) in the creep phase whenever the "
        "largest change of ω at any point since the last refresh exceeds this; once more at the "
        "phase's end (a nodal body: its K and reported frequencies).",
        0.02,
        check=in_range(0.0, 1.0, lo_open=True, hi_open=True),
        bad=(0.0,),
        allowed="0 < value < 1",
    ),
    Field(
        B + "creep.damage.max_step",
        "float",
        "Adaptive creep steps: the largest change of ω at any point in one step (with "
        "`creep_phase.max_increment` for the creep strain).",
        0.05,
        check=in_range(0.0, 1.0, lo_open=True),
        bad=(0.0,),
        allowed="0 < value ≤ 1",
    ),
    Field(
        B + "geometric_stiffening",
        "bool",
        "Add the geometric stiffness K_σ of the rigid-body "
        "inertia and gravity stresses (needed above the first bending frequency, e.g. spin-up); in "
        "trees also of the loads its children's joints put on its tip.",
        False,
        bad=("on",),
    ),
    Field(
        B + "coordinates",
        "str",
        "The elastic coordinates of the body in its floating frame: `modal` — the `modes` "
        "(clamped-interface eigenmodes and corrections), a few coordinates; `nodal` — every free "
        "displacement dof of its mesh (the joint face clamped, as for the modes), with the full "
        "mesh's inertia and stiffness in the same Kane terms: exact for the mesh, its n × n "
        "operators sparse (a step costs the mesh's nonzeros: 0.75 s at 1e4 dofs; README, "
        "`simulation.linear_solver`). A nodal body still computes "
        "`modes.count` eigenmodes, for their frequencies only; it takes no `modes.corrections` "
        "and no load or child at a point.",
        "modal",
        choices=("modal", "nodal"),
        bad=("full",),
    ),
    Field(
        B + "kinematics",
        "str",
        "The strain measure of the body: `small` — linear strain ε = ½(∇u + ∇uᵀ) about the "
        "undeformed shape (with K_σ where `geometric_stiffening` asks); `large` — finite "
        "deformation, total-Lagrangian: Green–Lagrange strain E = ½(∇u + ∇uᵀ + ∇uᵀ∇u), St "
        "Venant–Kirchhoff S = D : E, the internal force and tangent K_T = K + K_L + K_σ the UFL "
        "derivatives of the strain energy ∫ ½ S : E dV (fem.large_deformation; Eqs. 47–51), so "
        "stiffening under spin or tension comes out of the kinematics. With material.plasticity "
        "(and creep at its points, a temperature) the point material takes E and gives the second "
        "Piola–Kirchhoff S (additive split of E: a large-rotation, small-strain model; "
        "docs/theory.md). `large` needs coordinates = 'nodal' and takes no geometric_stiffening "
        "or initial state, and no temperature or creep without material.plasticity, in this "
        "version; its deflection limit is simulation.plausibility.max_deflection_ratio_large.",
        "small",
        choices=("small", "large"),
        bad=("finite",),
    ),
    Field(
        B + "modes.count",
        "int",
        "Clamped-interface modes kept in the modal basis; 0: a rigid "
        "body (the exact inertia of its mesh and tip mass, no modal coordinates; trees only, "
        "without geometric_stiffening or modes.corrections).",
        6,
        check=in_range(0, 60),
        bad=(-1, 100),
        allowed="0..60 (0: rigid)",
    ),
    Field(
        B + "modes.corrections",
        "strs",
        "Static correction modes appended to the eigenmodes "
        "(M-orthonormalised): `attachment` — the responses to a unit force and moment at the tip-face "
        "centre (where children attach; 2-D: F_x, F_y, M_z); `gravity` — to a unit uniform body "
        "force per direction (gravity, frame acceleration); `inertial` — to the unit centrifugal "
        "(θ̇²) and angular-acceleration (θ̈) loads about z; `loads` — to unit forces (and moments, "
        "where a load has one) spread as each of the body's `[[bodies.loads]]` on a facet group "
        "or the whole body is (not at points). Each makes the quasi-static response to its loads "
        "exact.",
        [],
        check=correction_names,
        bad=(["tip"], ["gravity", "gravity"]),
        allowed="distinct entries of `attachment`, `gravity`, `inertial`, `loads`",
    ),
    Field(
        B + "modes.thermal_correction",
        "bool",
        "With a temperature field, add its static "
        "thermal deformation to the basis (vibration modes alone miss e.g. the lateral expansion); "
        "likewise the static response to the load of an `initial_state`.",
        True,
        bad=(0,),
    ),
    Field(
        B + "modes.plastic_corrections",
        "int",
        "With `material.plasticity` on modal coordinates, the plastic-strain correction vectors added "
        "to the basis at set-up: the static responses to the plastic-strain loads of the zone where the "
        "lowest mode's stress, scaled to three times first yield, yields the material, ranked by strain energy "
        "outside the basis (docs/theory.md, Modal plasticity). More follow a plastic hinge closer (README: "
        "accuracy against the nodal body); 0: modes only.",
        16,
        check=in_range(0, 60),
        bad=(-1, 100),
        allowed="0..60",
    ),
    Field(
        B + "modes.creep_correction",
        "bool",
        "With `creep.during_dynamics`, add to the basis the "
        "static response to the creep strain increment at the start of the dynamic phase (the shape "
        "creep adds next; a creep phase's crept shape is always added).",
        True,
        bad=(1,),
    ),
    Field(
        B + "parent",
        "str",
        "The body this one hangs from: `ground`, or the name of an earlier "
        "body, at whose `attach` point (moving with its deflection and slope) the joint sits.",
        "ground",
        bad=("nobody",),
    ),
    Field(
        B + "attach",
        "site",
        "Where on the parent the joint sits (parent frame): `tip` (the "
        "tip-face centre, with the face's mean deflection and rotation), another facet group "
        "(`joint`, or a tag number of a mesh file: its centroid and means) or a point [x, y, z] of "
        "the parent (its deflection and rotation there). Only for a body with a parent.",
        "tip",
        bad=("middle", [2.0, 0.0, 0.0], [0.5, 0.0]),
        allowed="`tip`, `joint`, a facet tag ≥ 1, or [x, y, z] inside the parent",
    ),
    Field(
        B + "damping.ratio",
        "floats",
        "Structural damping of the elastic deformation: modal "
        "damping ratios ζ from the lowest mode of the reduced basis on (modes beyond the list, "
        "e.g. from corrections, take its last entry); C = M V diag(2ζω) Vᵀ M. Rigid motion is "
        "not damped. At most one of ratio/rayleigh.",
        None,
        check=damping_ratios,
        bad=([-0.01], [], [1.0]),
        allowed="0 ≤ ζ < 1, at most modes.count entries",
    ),
    Field(
        B + "damping.rayleigh",
        "floats",
        "Rayleigh structural damping [α, β] of the elastic "
        "deformation, C = α M + β K (mode k: ζ_k = α/(2ω_k) + β ω_k/2).",
        None,
        check=rayleigh_pair,
        unit="1/s, s",
        bad=([1e-4], [-1.0, 0.0]),
        allowed="[α, β], both ≥ 0",
    ),
    Field(
        B + "loads",
        "tables",
        "Applied loads on the body, an array of tables (`[[bodies.loads]]`, "
        "fields below): a force and moment at a point, spread uniformly over a facet group "
        "(a traction) or over the whole body (a body force).",
        [],
        bad=("tip", [1.0]),
        allowed="tables with the fields of `bodies[].loads[]`",
    ),
    Field(
        B + "joint.type",
        "str",
        "Joint to the parent: `revolute` about `axis`.",
        "revolute",
        choices=("revolute",),
        bad=("prismatic",),
    ),
    Field(
        B + "joint.axis",
        "floats",
        "Axis of the revolute joint (parent frame at the attachment "
        "point; inertial for ground), normalised. Other than ±z needs 3-D (`box`) bodies.",
        [0.0, 0.0, 1.0],
        check=nonzero_vector,
        bad=([0.0, 0.0, 0.0],),
        allowed="3 components, nonzero",
    ),
    Field(
        B + "joint.angle",
        "str",
        "Prescribed joint angle θ(t) as an expression of t "
        "(and [parameters]); θ̇, θ̈ are derived symbolically. At most one of angle/rate; with "
        "neither the joint is free.",
        None,
        unit="rad",
        bad=("t +", "foo*t"),
        allowed="expression of t",
    ),
    Field(
        B + "joint.rate",
        "str",
        "Prescribed joint rate θ̇(t) as an expression; θ is its integral from `angle0`.",
        None,
        unit="rad/s",
        bad=("cos(",),
        allowed="expression of t",
    ),
    Field(
        B + "joint.angle0",
        "float",
        "θ(0) when `rate` is given, and the initial angle of a free joint.",
        0.0,
        unit="rad",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.inf,),
        allowed="finite",
    ),
    Field(
        B + "joint.rate0",
        "float",
        "Initial rate of a free joint.",
        0.0,
        unit="rad/s",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.nan,),
        allowed="finite",
    ),
    Field(
        B + "joint.stiffness",
        "float",
        "Free joint: torsion spring k, τ = −k (θ − rest).",
        0.0,
        check=non_negative,
        unit="N m/rad",
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "joint.damping",
        "float",
        "Free joint: viscous damper c, τ = −c θ̇.",
        0.0,
        check=non_negative,
        unit="N m s/rad",
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "joint.rest",
        "float",
        "Free joint: the spring's rest angle.",
        0.0,
        unit="rad",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.inf,),
        allowed="finite",
    ),
    Field(
        B + "joint.torque",
        "str",
        "Free joint: applied torque τ(t) as an expression of t.",
        None,
        unit="N m",
        bad=("sin(",),
        allowed="expression of t",
    ),
    Field(
        B + "joint.translation",
        "str",
        "A prescribed translation ζ(t) of the joint point along `slide_axis` (the paper's ζ), as an expression of t.",
        None,
        unit="m",
        bad=("t**",),
        allowed="expression of t",
    ),
    Field(
        B + "joint.slide_free",
        "bool",
        "A free translation ζ along `slide_axis` (one more degree of freedom) instead of a prescribed `translation`.",
        False,
        bad=("yes",),
    ),
    Field(
        B + "joint.slide_stiffness",
        "float",
        "Free slide: spring k, F = −k (ζ − slide_rest).",
        0.0,
        check=non_negative,
        unit="N/m",
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "joint.slide_damping",
        "float",
        "Free slide: viscous damper c, F = −c ζ̇.",
        0.0,
        check=non_negative,
        unit="N s/m",
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        B + "joint.slide_rest",
        "float",
        "Free slide: the spring's rest position.",
        0.0,
        unit="m",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.inf,),
        allowed="finite",
    ),
    Field(
        B + "joint.slide_force",
        "str",
        "Free slide: applied force F(t) as an expression of t.",
        None,
        unit="N",
        bad=("t*(",),
        allowed="expression of t",
    ),
    Field(
        B + "joint.slide0",
        "float",
        "Initial position ζ(0) of a free slide.",
        0.0,
        unit="m",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.nan,),
        allowed="finite",
    ),
    Field(
        B + "joint.slide_rate0",
        "float",
        "Initial rate ζ̇(0) of a free slide.",
        0.0,
        unit="m/s",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.inf,),
        allowed="finite",
    ),
    Field(
        B + "joint.slide_axis",
        "floats",
        "Direction of `translation` (parent frame; inertial for ground), normalised.",
        [1.0, 0.0, 0.0],
        check=nonzero_vector,
        bad=([0.0, 0.0, 0.0],),
        allowed="3 components, nonzero",
    ),
    Field(
        "creep_phase.duration",
        "float",
        "Length of a quasi-static creep phase before the dynamic "
        "phase (0: none): each creeping body is held at its pose under gravity and temperature while it "
        "creeps (full nodal finite elements); its creep strain then loads the dynamic phase. In a tree "
        "every creeping body creeps under the loads of the tree held at its initial pose.",
        0.0,
        check=non_negative,
        unit="s",
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        "creep_phase.pose",
        "float",
        "Single link: the angle of its joint held during the creep phase "
        "(default: θ(0)). A tree is held at its joints' initial angles, every creeping body under its own "
        "weight and its children's.",
        None,
        unit="rad",
        check=lambda v: None if math.isfinite(v) else "a finite value",
        bad=(math.nan,),
        allowed="finite",
    ),
    Field(
        "creep_phase.max_increment",
        "float",
        "Adaptive step control: the largest equivalent creep-strain increment allowed in one step.",
        1.0e-4,
        check=in_range(0.0, 0.1, lo_open=True),
        bad=(0.0, 1.0),
        allowed="0 < value ≤ 0.1",
    ),
    Field(
        "creep_phase.first_step",
        "float",
        "First creep step (grows by up to 2× per step).",
        1.0,
        check=positive,
        unit="s",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        "creep_phase.max_steps",
        "int",
        "Stop with an error beyond this many creep steps.",
        2000,
        check=in_range(1, 10**7),
        bad=(0,),
        allowed="1..10⁷",
    ),
    Field(
        "simulation.t_end",
        "float",
        "End time of the dynamic phase.",
        0.2,
        check=positive,
        unit="s",
        bad=(0.0, -1.0),
        allowed="> 0",
    ),
    Field(
        "simulation.dt",
        "float",
        "Time step (fixed).",
        1.0e-4,
        check=positive,
        unit="s",
        bad=(0.0,),
        allowed="> 0, ≤ t_end",
    ),
    Field(
        "simulation.rho_inf",
        "float",
        "Generalized-α spectral radius at infinite frequency (1: no numerical damping, 0: maximal).",
        0.9,
        check=in_range(0.0, 1.0),
        bad=(1.5, -0.1),
        allowed="0 ≤ ρ∞ ≤ 1",
    ),
    Field(
        "simulation.initial",
        "str",
        "Initial elastic state, all with zero elastic rates: `rest` "
        "(zero deformation: the bodies start rotating rigidly), `static_gravity` (the static "
        "deflection under gravity and eigenstrains with every joint held at its initial angle, the "
        "paper's simulation 2; in a tree the static equilibrium of the whole tree) or `quasi_static` "
        "(equilibrium with every load at t = 0: gravity, eigenstrains, centrifugal and Euler of the "
        "prescribed motion and of free joints' initial rates, their accelerations taken as zero; no "
        "start-up transient).",
        "rest",
        choices=("rest", "static_gravity", "quasi_static"),
        bad=("moving",),
    ),
    Field(
        "simulation.newton_rtol",
        "float",
        "Relative residual tolerance of the Newton iterations (trees; a single link on a prescribed joint "
        "solves its affine equations exactly in one correction).",
        1e-10,
        check=in_range(0.0, 1e-3, lo_open=True),
        bad=(0.0, 0.1),
        allowed="0 < rtol ≤ 1e-3",
    ),
    Field(
        "simulation.plausibility.max_deflection_ratio",
        "float",
        "A run stops with status `implausible` once a flexible body's tip deflection (its "
        "|B_tip_u| probe) exceeds this fraction of its length: far beyond what its linear modes "
        "describe (a diverging spin-up, a pole of a prescribed angle).",
        0.2,
        check=positive,
        bad=(0.0, -0.1),
        allowed="> 0",
    ),
    Field(
        "simulation.plausibility.max_deflection_ratio_large",
        "float",
        "The same limit for a body with kinematics = 'large', which models deflections of the "
        "order of its length: the tip of an inextensible cantilever stays within 2 lengths of "
        "its undeformed place, so the default 1.5 only stops a run whose tip has folded back "
        "past a right angle far beyond any plausible load (a diverging step).",
        1.5,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        "simulation.plausibility.max_energy_growth",
        "float",
        "A run stops with status `implausible` once its energy balance E − W + D (mechanical "
        "energy, minus the probed work of its sources: driven joints, applied loads, free "
        "joints' torques, slide forces and prescribed slides, eigenstrains varying in time; "
        "plus the probed damping and plastic dissipation) grows above its start by more than "
        "this fraction of the run's energy scale (the largest sum so far of |each energy|, |W| "
        "and D, at least the strain energy of the bodies deflected to max_deflection_ratio). "
        "Every source is probed: the check runs on every scene.",
        0.05,
        check=positive,
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        "simulation.plausibility.action",
        "str",
        "`stop`: an implausible run ends there (status `implausible`, exit 1, outputs up to that "
        "step); `warn`: it goes on, with one warning per check and body and the findings in the "
        "summary's `plausibility` block.",
        "stop",
        choices=("stop", "warn"),
        bad=("ignore",),
    ),
    Field(
        "simulation.kernel",
        "str",
        "How the time step is computed: `compiled` (a numba kernel where one exists: the single "
        "driven link's fast path, with numba installed; elsewhere, and without numba, the Python "
        "step), `python` (always the Python step, the reference the kernel is tested against) or "
        "`auto` (compiled for runs of at least 5000 steps, where the kernel repays numba's 0.6 s "
        "start-up; Python below). `summary.json` `kernel` says which ran.",
        "auto",
        choices=("auto", "compiled", "python"),
        bad=("fortran",),
    ),
    Field(
        "simulation.linear_solver",
        "str",
        "How the Newton corrections of a scene with nodal bodies are solved (their Jacobians are "
        "sparse: the mesh's pattern and the dense rows of the rigid coordinates; modal scenes "
        "take dense LU): `superlu` (sparse LU of the matrix every rank holds, the fastest "
        "measured on 1 and 2 ranks up to 1e4 dofs: benchmarks/README.md, nodal bodies), `mumps` "
        "(PETSc KSP, MUMPS LU over the ranks, each its block of rows) or `iterative` (PETSc "
        "GMRES with BoomerAMG over the ranks, for large 3-D bodies). PETSc options go under the "
        "prefix `flexcreep_dynamics_` (PETSC_OPTIONS); a failed solve stops the step naming "
        "PETSc's reason, keeping the last state.",
        "superlu",
        choices=("superlu", "mumps", "iterative"),
        bad=("cholesky",),
    ),
    Field(
        "output.every",
        "int",
        "Write XDMF every this many steps (probes are recorded every step).",
        10,
        check=in_range(1, 10**9),
        bad=(0,),
        allowed="1..10⁹",
    ),
    Field("output.xdmf", "bool", "Write XDMF time series per body.", True, bad=("yes",)),
    Field("output.plots", "bool", "Write PNG plots of the probe series.", True, bad=(1,)),
    Field(
        "output.checkpoint_wall",
        "float",
        "Write a checkpoint (the whole state a run needs to go on exactly, `flexcreep run SCENE "
        "--resume FOLDER`) at least this often in wall time: of the dynamic phase to `checkpoint.npz` "
        "in the output folder, of a creep phase (and at its end) to `checkpoint.creep.npz`; 0: none "
        "by wall time (with `checkpoint_every = 0`: no checkpoints at all).",
        60.0,
        unit="s",
        check=non_negative,
        bad=(-1.0,),
        allowed="≥ 0",
    ),
    Field(
        "output.checkpoint_every",
        "float",
        "Also write a checkpoint every this much simulated time; 0: none by simulated time. In the "
        "dynamic phase: seconds of t, rounded to whole steps of `simulation.dt` (at least one). In a "
        "creep phase: seconds of hold time (those of `creep_phase.duration`), after the first step "
        "at or past each multiple (a value sized for the dynamic phase checkpoints every creep step).",
        0.0,
        unit="s",
        check=non_negative,
        bad=(-0.5,),
        allowed="≥ 0",
    ),
    Field(
        "static.pressure",
        "float",
        "A static load path instead of a motion: the pressure on the bore of a `quarter_annulus` "
        "body, reached in `static.steps` equal proportional steps (each cut in halves where Newton "
        "fails; a perfectly plastic specimen stops at its limit load). `joint`, `modes`, "
        "`simulation` and `output.every` play no part.",
        None,
        check=positive,
        unit="Pa",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        "static.steps",
        "int",
        "Equal load steps to `static.pressure` (each a converged, recorded level).",
        20,
        check=in_range(1, 10**5),
        bad=(0,),
        allowed="1..10⁵",
    ),
    Field(
        "static.min_step",
        "float",
        "The smallest load step, as a fraction of `static.pressure`: a step that fails at it ends "
        "the path with the limit load (the last pressure carried).",
        1e-3,
        check=in_range(0.0, 1.0, lo_open=True),
        bad=(0.0, 2.0),
        allowed="0 < min_step ≤ 1",
    ),
    Field(
        "accuracy.probe",
        "str",
        "Target the error of this probe instead of a discretization: a column of probes.csv, "
        "`<body>_` then `tip_ux`, `tip_uy`, `tip_uz` (a box), `joint_torque`, `joint_Fx`, `joint_Fy`, "
        "`joint_Fz` (a box) or `angle` (a free joint); in a one-body scene the body's name may be left "
        "out (`tip_uy`). flexcreep then chooses `modes.count` of every flexible body, `simulation.dt` and "
        "`mesh.divisions` (or `mesh.size`) from error estimates of trial runs (starting from 2 modes, 20 "
        "steps per period of the lowest mode and the scene's mesh, which it only refines), runs, and reports "
        "the estimates and the choices in summary.json `accuracy` "
        "(`flexcreep explain` shows the plan of the search).",
        None,
        check=lambda v: None if v.strip() else "a probe name, e.g. 'tip_uy'",
        bad=("",),
        allowed="a probe of the scene (see the doc)",
    ),
    Field(
        "accuracy.rtol",
        "float",
        "The error allowed on `accuracy.probe`: the largest difference over the run's steps from the "
        "converged run, divided by the converged run's largest |value| (the probe's peak). Shared "
        "equally between the modal truncation (the change when the next modes join), the time step "
        "(step doubling, Richardson) and the mesh (one refinement of every division).",
        None,
        check=in_range(1e-6, 0.5),
        bad=(0.0, 1.0),
        allowed="1e-6 ≤ rtol ≤ 0.5",
    ),
    Field(
        "accuracy.max_modes",
        "int",
        "The most eigenmodes per flexible body the search may choose (it stops with an error if the "
        "truncation estimate still exceeds its share there).",
        30,
        check=in_range(1, 60),
        bad=(0, 61),
        allowed="1..60",
    ),
    Field(
        "limits.max_steps",
        "int",
        "Refuse a dynamic phase of more time steps (t_end / dt) than this "
        "before any work (the message gives the estimated wall time and memory); raise it to run a "
        "longer one.",
        10**6,
        check=in_range(1, 10**12),
        bad=(0,),
        allowed="1..10¹²",
    ),
    Field(
        "limits.max_cells",
        "int",
        "Refuse a body whose mesh would have more cells than this "
        "(estimated from mesh.divisions or mesh.size before meshing); raise it for a finer mesh.",
        10**6,
        check=in_range(1, 10**12),
        bad=(0,),
        allowed="1..10¹²",
    ),
)
LOAD_FIELDS: tuple[Field, ...] = (
    Field(
        LOAD + "at",
        "site",
        "Where the load acts (body frame): a point [x, y, z] of the body, "
        "a facet group — `tip`, `joint` or a tag number of a mesh file — over which it is spread "
        "uniformly (a traction), or `body`: spread uniformly over the volume (a body force).",
        REQUIRED,
        bad=("top", [0.5, 1.0, 0.0], 0),
        allowed="[x, y, z] inside the body, `tip`, `joint`, `body` or a facet tag ≥ 1",
    ),
    Field(
        LOAD + "force",
        "exprs",
        "Resultant force, 3 components, each an expression of t (and "
        "[parameters]) or a number; a 2-D body takes no z component.",
        None,
        unit="N",
        bad=(["0", "t +", "0"], [0.0, 1.0]),
        allowed="3 expressions of t or numbers",
    ),
    Field(
        LOAD + "moment",
        "exprs",
        "Resultant moment about the site, as `force`; a 2-D body takes only the z component.",
        None,
        unit="N m",
        bad=(["sin(", "0", "0"],),
        allowed="3 expressions of t or numbers",
    ),
    Field(
        LOAD + "frame",
        "str",
        "`body`: the components turn with the body (a follower load); "
        "`inertial`: they are fixed in space (a dead load).",
        "body",
        choices=("body", "inertial"),
        bad=("world",),
    ),
)
PLY = B + "material.laminate[]."
PLY_FIELDS: tuple[Field, ...] = (
    Field(
        PLY + "thickness",
        "float",
        "Thickness of the ply.",
        REQUIRED,
        check=positive,
        unit="m",
        bad=(0.0,),
        allowed="> 0",
    ),
    Field(
        PLY + "angle",
        "float",
        "Angle of the ply's fibre (axis 1) from the body x axis towards y.",
        0.0,
        check=lambda v: None if math.isfinite(v) else "a finite value",
        unit="degrees",
        bad=(math.inf,),
        allowed="finite",
    ),
)
FIELDS_BY_PATH = {f.path: f for f in FIELDS + LOAD_FIELDS + PLY_FIELDS}
ORTHOTROPIC_CONSTANTS = ("E1", "E2", "E3", "nu12", "nu13", "nu23", "G12", "G13", "G23")
ORTHOTROPIC_OPTIONAL = ("alpha1", "alpha2", "alpha3", "angle", "nu21", "nu31", "nu32")


def orthotropic_keys(v: dict) -> str | None:
    missing = [k for k in ORTHOTROPIC_CONSTANTS if k not in v]
    unknown = [k for k in v if k not in ORTHOTROPIC_CONSTANTS + ORTHOTROPIC_OPTIONAL]
    if not (missing or unknown):
        return None
    problem = "; ".join(f"{what} {keys}" for what, keys in (("missing", missing), ("unknown", unknown)) if keys)
    return f"the keys {', '.join(ORTHOTROPIC_CONSTANTS)} and optionally {', '.join(ORTHOTROPIC_OPTIONAL)} ({problem})"


def anisotropic_material(body: dict, where: str):
    """The OrthotropicElastic or Laminate of a validated body's material table (None for an
    isotropic one); the material's own checks (reciprocity, definiteness) as SceneError."""
    from flexcreep.materials.orthotropic import Laminate, OrthotropicElastic, Ply

    mat = body["material"]
    o = mat["orthotropic"]
    if o is None:
        return None
    name = f"{where}.material.orthotropic"
    try:
        ply = OrthotropicElastic(
            *(o[k] for k in ORTHOTROPIC_CONSTANTS),
            density=mat["density"],
            alpha=tuple(o.get(f"alpha{k}", 0.0) for k in (1, 2, 3)),
            angle=o.get("angle", 0.0),
            **{k: o[k] for k in ("nu21", "nu31", "nu32") if k in o},
            name=name,
        )
        if mat["laminate"] is None:
            return ply
        return Laminate(tuple(Ply(ply, p["thickness"], p["angle"]) for p in mat["laminate"]), name=f"{where}.material")
    except ValueError as err:
        raise SceneError(str(err)) from None


def _validate_elasticity(body: dict, where: str) -> None:
    """Isotropic (E or E_table, nu) or anisotropic (orthotropic, and a laminate of it), and what
    an anisotropic body refuses, with the reason."""
    material = body["material"]
    m = f"{where}.material"
    if material["laminate"] is not None:
        material["laminate"] = [
            _validate_tree(p, prefix=PLY, label=f"{m}.laminate[{k}].", fields=PLY_FIELDS)
            for k, p in enumerate(material["laminate"])
        ]
        if material["orthotropic"] is None:
            raise SceneError(f"{m}.laminate needs the plies' constants: give {m}.orthotropic")
        if "angle" in material["orthotropic"]:
            raise SceneError(
                f"{m}.orthotropic.angle = {material['orthotropic']['angle']} with {m}.laminate: "
                "each ply's angle is its own (laminate[].angle)"
            )
        total = sum(p["thickness"] for p in material["laminate"])
        thickness = body["geometry"]["thickness"]
        if abs(total - thickness) > 1e-6 * thickness:
            raise SceneError(
                f"{m}.laminate: the ply thicknesses sum to {total:.9g} m, need geometry.thickness = {thickness} m"
            )
    if material["orthotropic"] is None:
        if material["nu"] is None:
            raise SceneError(f"{m}.nu: required field is missing (Poisson's ratio; or give {m}.orthotropic)")
        if body["creep"]["a66"] is not None:
            raise SceneError(
                f"{where}.creep.a66 = {body['creep']['a66']} needs {m}.orthotropic: it shapes the matrix creep "
                "of a ply (an isotropic body creeps by von Mises)"
            )
        return
    given = [k for k in ("E", "E_table", "nu", "alpha_table") if material[k] is not None]
    given += ["alpha"] if material["alpha"] != 0 else []
    if given:
        raise SceneError(
            f"{m}: give {', '.join(given)} or orthotropic, not both (an orthotropic ply has its own "
            "E1, E2, E3, nu12, ..., alpha1, alpha2, alpha3)"
        )
    creep = body["creep"]
    refused = None
    if creep["law"] == "andrade":
        refused = (
            f"{where}.creep.law = 'andrade'",
            "its instantaneous strain ε0 = σ/E takes the isotropic E; use norton, bailey_norton_*, garofalo "
            "or expression for the matrix",
        )
    elif creep["damage"]["B"] is not None:
        refused = (
            f"{where}.creep.damage.B = {creep['damage']['B']}",
            "creep damage degrades an isotropic D (materials.damage); the matrix creep of a ply has none",
        )
    elif body["geometry"]["kind"] == "rectangle" and material["stress_state"] == "plane_strain":
        refused = (
            f"{m}.stress_state = 'plane_strain'",
            "the plane-strain stress output needs σ_zz of the anisotropic eigenstrain; use plane_stress or a box",
        )
    if refused:
        raise SceneError(f"{refused[0]} with {m}.orthotropic is not available: {refused[1]}")
    _validate_matrix_creep(creep, where)
    anisotropic_material(body, where)


def _validate_matrix_creep(creep: dict, where: str) -> None:
    """An orthotropic body's creep law acts on its matrix: Sun & Chen's a66 goes with it."""
    if creep["law"] == "none":
        if creep["a66"] is not None:
            raise SceneError(f"{where}.creep.a66 = {creep['a66']} is given without a creep law ({where}.creep.law)")
        return
    if creep["a66"] is None:
        raise SceneError(
            f"{where}.creep.a66: required field is missing with {where}.material.orthotropic and "
            f"{where}.creep.law = {creep['law']!r} (Sun & Chen's shear coefficient of the matrix creep, > 0, "
            "e.g. 1.5; docs/theory.md)"
        )


def default_scene_path() -> Path:
    return Path(str(resources.files("flexcreep.scene") / "paper_arm.toml"))


def load(path: str | Path | None = None, overrides: list[str] = ()) -> dict:
    """Read, override and validate a scene file (the built-in paper arm when ``path`` is None)."""
    path = Path(path) if path is not None else default_scene_path()
    if not path.exists():
        raise SceneError(f"scene file {str(path)!r} does not exist")
    if path.is_dir():
        raise SceneError(f"scene file {str(path)!r} is a folder; need a TOML file")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise SceneError(f"scene file {str(path)!r} is not text (not UTF-8); need a TOML file") from None
    except OSError as err:
        raise SceneError(f"scene file {str(path)!r} cannot be read: {err.strerror or err}") from None
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{path}: not valid TOML: {err}") from None
    for item in overrides:
        apply_override(raw, item)
    return validate(raw, base=path.parent)


def apply_override(raw: dict, item: str) -> None:
    """``simulation.dt=1e-4`` or ``bodies.0.modes.count=8``: the value is parsed as TOML
    (a bare word is taken as a string); an empty value (``bodies.0.joint.rate=``) removes
    the field, so its default applies."""
    if "=" not in item:
        raise SceneError(f"--set {item!r}: expected KEY=VALUE, e.g. simulation.dt=1e-4")
    key, text = item.split("=", 1)
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text  # a bare string such as an expression
    node = raw
    parts = key.strip().split(".")
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise SceneError(f"--set {item!r}: {part!r} is not an index of the list (0..{len(node) - 1})")
            node = node[int(part)]
        else:
            node = node.setdefault(part, {})
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list) and depth == len(parts) - 2:
            raise SceneError(
                f"--set {item!r}: {where!r} is an array; set it whole ({where}=[...]) "
                f"or a field of one of its tables ({where}.0.KEY=...)"
            )
        if not isinstance(node, (dict, list)):
            raise SceneError(f"--set {item!r}: {where!r} is a {type(node).__name__}, not a table")
    if text.strip():
        node[parts[-1]] = value
    else:
        node.pop(parts[-1], None)


def validate(raw: dict, base: Path = Path(".")) -> dict:
    """Check every field, fill defaults, and return the scene as nested dicts."""
    raw = copy.deepcopy(raw)
    bodies = raw.pop("bodies", None)
    if not isinstance(bodies, list) or not bodies:
        raise SceneError("bodies: need a non-empty array of tables ([[bodies]])")
    scene = _validate_tree(raw, prefix="")
    horizon = max(scene["creep_phase"]["duration"], scene["simulation"]["t_end"])  # a series must cover it
    scene["bodies"] = [_validate_body(b, i, base, scene["parameters"], horizon) for i, b in enumerate(bodies)]
    if is_static(scene):
        _validate_static(scene)
        return scene
    for i, body in enumerate(scene["bodies"]):
        if body["geometry"]["kind"] == "quarter_annulus":
            raise SceneError(
                f"bodies[{i}].geometry.kind = 'quarter_annulus' needs static.pressure (a static load path)"
            )
    sim = scene["simulation"]
    if sim["dt"] > sim["t_end"]:
        raise SceneError(f"simulation.dt = {sim['dt']} is larger than simulation.t_end = {sim['t_end']}")
    _check_steps(sim, scene["limits"]["max_steps"])
    for i, body in enumerate(scene["bodies"]):
        _check_geometry(body["geometry"], f"bodies[{i}].geometry")
        # the facet tags its mesh must have: its loads' sites, its children's attachments
        sites = [(load["at"], f"bodies[{i}].loads[{k}].at") for k, load in enumerate(body["loads"])]
        sites += [
            (c["attach"], f"bodies[{j}].attach") for j, c in enumerate(scene["bodies"]) if c["parent"] == body["name"]
        ]
        facets = {at: field for at, field in sites if isinstance(at, int) and not isinstance(at, bool)}
        _check_mesh_size(body, f"bodies[{i}]", scene["limits"]["max_cells"], facets)
    creeping = [b["creep"]["law"] != "none" for b in scene["bodies"]]
    if scene["creep_phase"]["duration"] > 0 and not any(creeping):
        raise SceneError(
            f"creep_phase.duration = {scene['creep_phase']['duration']} but no body has a "
            "creep law (bodies[].creep.law)"
        )
    for i, body in enumerate(scene["bodies"]):
        creep = body["creep"]
        if creep["during_dynamics"] and creep["law"] == "none":
            raise SceneError(f"bodies[{i}].creep.during_dynamics = true needs a creep law (bodies[{i}].creep.law)")
        if creep["law"] != "none" and scene["creep_phase"]["duration"] == 0 and not creep["during_dynamics"]:
            raise SceneError(
                f"bodies[{i}].creep.law is set but creep_phase.duration = 0 and "
                f"bodies[{i}].creep.during_dynamics = false: the creep would never act; give "
                "the creep phase's duration or let creep continue during the dynamics"
            )
    from flexcreep.multibody.motion import PrescribedAngle

    _validate_topology(scene)
    _validate_accuracy(scene)
    _validate_nodal(scene)  # before the rigid bodies': modes.count means another thing for a nodal body
    for i, body in enumerate(scene["bodies"]):
        plasticity(body, f"bodies[{i}]")  # validates the plasticity table
        elastic_law(body, f"bodies[{i}]")  # and the nonlinear elastic law
    _validate_rigid(scene)
    for i, body in enumerate(scene["bodies"]):
        joint = body["joint"]
        if joint["angle"] is None and joint["rate"] is None:
            continue  # a free joint
        try:
            PrescribedAngle.from_scene(
                angle=joint["angle"],
                rate=joint["rate"],
                angle0=joint["angle0"],
                parameters=scene["parameters"],
                field=f"bodies[{i}].joint",
            )
        except Exception as err:  # sympy/math raise many kinds; name the field if they did not
            message = str(err)
            if not message.startswith(f"bodies[{i}].joint"):
                key = "angle" if joint["angle"] is not None else "rate"
                message = f"bodies[{i}].joint.{key} = {joint[key]!r} cannot be evaluated: {message}"
            raise SceneError(message) from None
    return scene


def is_static(scene: dict) -> bool:
    """Whether a validated scene is a static load path (``[static]``) rather than a motion."""
    return scene["static"]["pressure"] is not None


def _validate_static(scene: dict) -> None:
    """A static load path: one quarter-annulus body under the bore pressure, nothing that moves."""
    bodies = scene["bodies"]
    kinds = [b["geometry"]["kind"] for b in bodies]
    if len(bodies) != 1 or kinds[0] != "quarter_annulus":
        raise SceneError(
            f"static.pressure = {scene['static']['pressure']} needs exactly one body of geometry.kind = "
            f"'quarter_annulus' (the scene has {len(bodies)}: {kinds})"
        )
    if any(scene["gravity"]):
        raise SceneError(f"gravity = {scene['gravity']} with static.pressure: the static specimen takes no gravity")
    body, where = bodies[0], "bodies[0]"
    radial, circumferential = body["mesh"]["divisions"]
    cells = 2 * radial * circumferential
    if cells > scene["limits"]["max_cells"]:
        raise SceneError(
            f"{where}.mesh.divisions = {body['mesh']['divisions']} gives {cells} cells, more than "
            f"limits.max_cells = {scene['limits']['max_cells']}"
        )
    if plasticity({**body, "coordinates": "nodal"}, where) is None:  # a static specimen is on its nodal coordinates
        raise SceneError(
            f"static.pressure with {where}.material.plasticity.criterion = 'none': the static path needs a "
            "yield criterion ('von_mises' or 'tresca'); an elastic specimen is linear (Lamé) and not offered here"
        )
    if scene["accuracy"]["probe"] is not None:
        raise SceneError(
            f"accuracy.probe = {scene['accuracy']['probe']!r} with static.pressure: an error target is for "
            "motions (its estimates are of the dynamics)"
        )


#: The probes an error-targeted run may aim at (per body; the Probes class of coupling.run names them).
ACCURACY_PROBES = ("tip_ux", "tip_uy", "tip_uz", "joint_torque", "joint_Fx", "joint_Fy", "joint_Fz", "angle")


def accuracy_column(scene: dict) -> str | None:
    """The probes.csv column ``accuracy.probe`` names (a one-body scene's may omit the body)."""
    probe = scene["accuracy"]["probe"]
    if probe is None or len(scene["bodies"]) != 1 or probe.startswith(scene["bodies"][0]["name"] + "_"):
        return probe
    return f"{scene['bodies'][0]['name']}_{probe}"


def _validate_accuracy(scene: dict) -> None:
    """An error target names a probe of the scene and its tolerance, on a scene whose trial runs
    are dynamics alone (no creep, plasticity, nodal or large-deformation body)."""
    acc = scene["accuracy"]
    if (acc["probe"] is None) != (acc["rtol"] is None):
        given, missing = ("probe", "rtol") if acc["rtol"] is None else ("rtol", "probe")
        raise SceneError(f"accuracy.{given} = {acc[given]!r} needs accuracy.{missing} (give both, or neither)")
    if acc["probe"] is None:
        return
    column = accuracy_column(scene)
    names = {b["name"]: b for b in scene["bodies"]}
    body = next(
        (names[n] for n in names if column.startswith(n + "_") and column[len(n) + 1 :] in ACCURACY_PROBES), None
    )
    allowed = ", ".join(f"{n}_{q}" for n in names for q in ACCURACY_PROBES)
    if body is None:
        raise SceneError(f"accuracy.probe = {acc['probe']!r} is not allowed: need one of {allowed}")
    quantity, box = column[len(body["name"]) + 1 :], body["geometry"]["kind"] == "box"
    why = None
    if quantity.startswith("tip_") and body["modes"]["count"] == 0:
        why = "the body is rigid (modes.count = 0): it has no tip displacement"
    elif quantity in ("tip_uz", "joint_Fz") and not box:
        why = "a 2-D body (geometry.kind = 'rectangle') has no z component"
    elif quantity == "angle" and (body["joint"]["angle"] is not None or body["joint"]["rate"] is not None):
        why = "the joint's angle is prescribed: it has no error to target"
    if why:
        raise SceneError(f"accuracy.probe = {acc['probe']!r} is not allowed: {why}")
    if all(b["modes"]["count"] == 0 for b in scene["bodies"]):
        raise SceneError(
            "accuracy with every body rigid (modes.count = 0): there are no modes, mesh or vibrations to choose for"
        )
    for i, b in enumerate(scene["bodies"]):
        fixed = (
            ("creep.law", b["creep"]["law"] != "none"),
            ("coordinates", b["coordinates"] == "nodal"),
            ("kinematics", b["kinematics"] == "large"),
            ("material.plasticity.criterion", b["material"]["plasticity"]["criterion"] != "none"),
        )
        for key, on in fixed:
            if on:
                raise SceneError(
                    f"accuracy with bodies[{i}].{key} = {_value_at(b, key)!r}: not available in this version "
                    "(the search repeats the dynamics alone per trial: creep phases, plastic and nodal "
                    "point states, and large deformations are not part of its estimates)"
                )


def _value_at(body: dict, key: str):
    node = body
    for part in key.split("."):
        node = node[part]
    return node


#: Rough costs for the estimates in the limits' messages: the default scene's loop cost per step
#: and the memory of one probe row held until the run ends.
SECONDS_PER_STEP, BYTES_PER_ROW = 1.5e-4, 500


def _check_steps(sim: dict, max_steps: int) -> None:
    """``dt`` divides ``t_end`` (the fixed-step loop ends exactly at t_end: we refuse rather
    than shorten the last step, whose different size would change the integrator's
    coefficients) and the step count is within ``limits.max_steps``."""
    t_end, dt = sim["t_end"], sim["dt"]
    steps = t_end / dt
    n = max(1, round(steps))
    if abs(steps - n) > 1e-9 * max(1.0, steps):  # rounding of t_end / dt, not a user's fraction
        shorter = math.ceil(steps)
        raise SceneError(
            f"simulation.dt = {dt} does not divide simulation.t_end = {t_end} ({steps:.6g} steps): "
            f"need a whole number of steps, e.g. dt = {t_end / shorter:.6g} ({shorter} steps)"
        )
    if n > max_steps:
        raise SceneError(
            f"simulation.t_end / simulation.dt = {t_end} / {dt} = {n:.3g} steps exceeds "
            f"limits.max_steps = {max_steps}: about {n * SECONDS_PER_STEP / 3600:.3g} h of wall time "
            f"and {n * BYTES_PER_ROW / 1e9:.3g} GB of probe rows; raise limits.max_steps to run it"
        )


#: Bounds of a link that meshes well: gmsh's geometric tolerances are absolute (~1e-8 m built-in,
#: ~1e-7 m OpenCASCADE), and cells of a very slender link degenerate.
MIN_SIZE, MAX_ASPECT = 1e-6, 1e4


def _check_geometry(g: dict, where: str) -> None:
    """No dimension below MIN_SIZE; the meshed extents (a rectangle's length and height, a
    box's three) at most MAX_ASPECT apart."""
    sizes = {"length": g["length"], "height": g["height"], "thickness": g["thickness"]}
    for key, value in sizes.items():
        if value < MIN_SIZE:
            raise SceneError(f"{where}.{key} = {value} is too small to mesh: need ≥ {MIN_SIZE} m")
    meshed = sizes if g["kind"] == "box" else {k: sizes[k] for k in ("length", "height")}
    big, small = max(meshed, key=meshed.get), min(meshed, key=meshed.get)
    if meshed[big] > MAX_ASPECT * meshed[small]:
        raise SceneError(
            f"{where}: {big} = {meshed[big]} is {meshed[big] / meshed[small]:.3g} times {small} = "
            f"{meshed[small]}; need at most {MAX_ASPECT:g} (the cells would degenerate)"
        )


def _check_mesh_size(body: dict, where: str, max_cells: int, facets: dict[int, str]) -> None:
    """The cell count a mesh spec gives (structured: exact; by size: estimated, then counted
    once meshed; a mesh file, checked by fem.mesh.check_msh: counted), within
    ``limits.max_cells``; and enough free degrees of freedom for ``modes.count`` (structured:
    closed form; otherwise counted); a file must tag the ``facets`` (tag -> the field asking
    for it)."""
    mesh, g = body["mesh"], body["geometry"]
    box, p, estimated, free = g["kind"] == "box", mesh["order"], False, None
    if mesh["divisions"] is not None:
        n = mesh["divisions"]
        cells, spec = (6 if box else 2) * math.prod(n), f"{where}.mesh.divisions = {n}"
        # clamped joint face (x = 0) removed: the free Lagrange nodes of the structured grid
        free = (3 if box else 2) * p * n[0] * math.prod(p * k + 1 for k in n[1:])
    elif mesh["size"] is not None:
        h = mesh["size"]
        extent = [max(1.0, x / h) for x in (g["length"], g["height"], *([g["thickness"]] if box else []))]
        cells, spec, estimated = (6 if box else 2) * math.prod(extent), f"{where}.mesh.size = {h}", True
        if cells <= max_cells:  # known once meshed: meshed now (the run reads it from the cache) and counted
            from flexcreep.fem.mesh import LinkGeometry, MeshSpec, generated_counts

            link = LinkGeometry(g["kind"], g["length"], g["height"], g["thickness"])
            counts = generated_counts(link, MeshSpec(size=h, diagonal=mesh["diagonal"]), p)
            cells, free, estimated = counts.cells, counts.free_dofs, False
    else:
        from flexcreep.fem.mesh import LinkGeometry, check_msh

        spec = f"{where}.mesh.file = {mesh['file']!r}"
        try:
            link = LinkGeometry(g["kind"], g["length"], g["height"], g["thickness"])
            counts = check_msh(Path(mesh["file"]), link, f"{where}.mesh.file", p, max_cells, facets)
        except ValueError as err:
            raise SceneError(str(err)) from None
        cells, free = counts.cells, counts.free_dofs
    if cells > max_cells:
        raise SceneError(
            f"{spec} gives {'about ' if estimated else ''}{cells:.3g} cells, more than "
            f"limits.max_cells = {max_cells}: coarsen the mesh, or raise limits.max_cells to mesh it"
        )
    count = body["modes"]["count"]
    if free is not None and count >= free:
        raise SceneError(
            f"{where}.modes.count = {count} needs more degrees of freedom than {spec} with "
            f"mesh.order = {p} has ({free} free): ask for at most {free - 1} modes or refine "
            "the mesh"
        )


def _check_geometry_kind(body: dict, where: str) -> None:
    """The geometry fields of its kind (a link's length and height, an annulus' radii), and
    nothing a static specimen cannot take (its fields are read by coupling.static_path)."""
    g, mesh, kind = body["geometry"], body["mesh"], body["geometry"]["kind"]
    needed, foreign = ("length", "height"), ("inner_radius", "outer_radius")
    if kind == "quarter_annulus":
        needed, foreign = foreign, needed
    for key in needed:
        if g[key] is None:
            doc = next(f.doc for f in FIELDS if f.path == f"{B}geometry.{key}")
            raise SceneError(f"{where}.geometry.{key}: required field is missing ({doc})")
    for key in foreign:
        if g[key] is not None:
            raise SceneError(f"{where}.geometry.{key} = {g[key]} is not allowed for geometry.kind = {kind!r}")
    if kind != "quarter_annulus":
        if mesh["grading"] != 1.0:
            raise SceneError(f"{where}.mesh.grading = {mesh['grading']} is for a quarter_annulus; a {kind} takes 1")
        return
    if not g["inner_radius"] < g["outer_radius"]:
        raise SceneError(
            f"{where}.geometry: inner_radius = {g['inner_radius']} and outer_radius = {g['outer_radius']} "
            "are not allowed: need inner_radius < outer_radius"
        )
    if mesh["size"] is not None or mesh["file"] is not None:
        raise SceneError(f"{where}.mesh: a quarter_annulus is meshed by divisions = [radial, circumferential]")
    static = {
        "temperature.kind": body["temperature"]["kind"] != "none",
        "creep.law": body["creep"]["law"] != "none",
        "loads": bool(body.get("loads")),
        "parent": body["parent"] != "ground",
        "material.orthotropic": body["material"]["orthotropic"] is not None,
        "material.E_table": body["material"]["E_table"] is not None,
        "initial_state": any(
            body["initial_state"][k + s] is not None
            for k in ("strain", "stress")
            for s in ("", "_expressions", "_file")
        ),
    }
    for key, given in static.items():
        if given:
            raise SceneError(
                f"{where}.{key} with geometry.kind = 'quarter_annulus': not available in this version (the static "
                "specimen takes an isotropic material, elastic or plastic, and the pressure of static.pressure)"
            )


def _validate_body(raw, index: int, base: Path, parameters: dict, horizon: float) -> dict:
    if not isinstance(raw, dict):
        raise SceneError(f"bodies[{index}]: expected a table, got {raw!r}")
    body = _validate_tree(raw, prefix=B, label=f"bodies[{index}].")
    where = f"bodies[{index}]"
    _check_geometry_kind(body, where)
    mesh = body["mesh"]
    kind = body["geometry"]["kind"]
    given = [k for k in ("divisions", "size", "file") if mesh[k] is not None]
    if not given:
        mesh["divisions"] = {"rectangle": [20, 2], "box": [20, 2, 1], "quarter_annulus": [32, 8]}[kind]
    elif len(given) > 1:
        raise SceneError(f"{where}.mesh: give one of divisions, size or file, not {given}")
    dim = 3 if kind == "box" else 2
    if mesh["divisions"] is not None and len(mesh["divisions"]) != dim:
        raise SceneError(
            f"{where}.mesh.divisions = {mesh['divisions']} needs {dim} entries for a {body['geometry']['kind']}"
        )
    if mesh["file"] is not None:
        mesh["file"] = str((base / mesh["file"]).resolve())  # checked with the geometry (_check_mesh_size)
    joint = body["joint"]
    if joint["angle"] is not None and joint["rate"] is not None:
        raise SceneError(f"{where}.joint: give at most one of 'angle' or 'rate' (neither: a free joint)")
    from flexcreep.multibody.motion import PrescribedAngle, parse_time_expression

    if joint["slide_free"] and joint["translation"] is not None:
        raise SceneError(f"{where}.joint: give at most one of 'translation' (prescribed) and 'slide_free = true'")
    try:
        if joint["torque"] is not None:
            parse_time_expression(joint["torque"], parameters, f"{where}.joint.torque")
        if joint["slide_force"] is not None:
            parse_time_expression(joint["slide_force"], parameters, f"{where}.joint.slide_force")
        if joint["translation"] is not None:
            PrescribedAngle.from_scene(
                angle=joint["translation"], parameters=parameters, field=f"{where}.joint.translation"
            )
    except ValueError as err:
        raise SceneError(str(err).replace(f"{where}.joint.translation.angle", f"{where}.joint.translation")) from None
    material = body["material"]
    _validate_elasticity(body, where)
    if material["orthotropic"] is None and (material["E"] is None) == (material["E_table"] is None):
        raise SceneError(
            f"{where}.material.E: required field is missing (Young's modulus; or give {where}.material.E_table)"
            if material["E"] is None
            else f"{where}.material: give E = {material['E']} or E_table, not both"
        )
    if material["alpha_table"] is not None and material["alpha"] != 0:
        raise SceneError(f"{where}.material: give alpha = {material['alpha']} or alpha_table, not both")
    creep = body["creep"]
    if creep["law"] == "andrade" and material["E_table"] is not None:
        raise SceneError(
            f"{where}.creep.law = 'andrade' takes ε0 = σ/E with a scalar {where}.material.E; "
            "it is not available with material.E_table in this version"
        )
    from flexcreep.materials.creep import law_from_fields

    for law in {creep["law"], "expression" if creep["expression"] else "none"} - {"none"}:
        try:  # an expression is checked whenever it is given, as temperature expressions are
            law_from_fields(
                law,
                creep,
                E=body["material"]["E"],
                parameters=parameters,
                activation_energy=creep["activation_energy"],
                name=f"{where}.creep",
            )
        except ValueError as err:
            raise SceneError(str(err)) from None
    planar = body["geometry"]["kind"] == "rectangle"
    creeps_at_plastic_points = material["plasticity"]["criterion"] != "none" and body["coordinates"] == "nodal"
    if (
        creep["law"] != "none"
        and planar
        and material["stress_state"] == "plane_strain"
        and not creeps_at_plastic_points
    ):
        raise SceneError(
            f"{where}.material.stress_state = 'plane_strain' with {where}.creep.law = "
            f"{creep['law']!r}: creep is available for plane_stress links, 3-D bodies and plastic "
            "nodal bodies (the creep phase's nodal solver is in-plane)"
        )
    _check_damage(creep, where)
    if creep["activation_energy"] > 0 and body["temperature"]["kind"] == "none":
        raise SceneError(
            f"{where}.creep.activation_energy = {creep['activation_energy']} needs a "
            f"temperature field ({where}.temperature.kind)"
        )
    temperature = body["temperature"]
    if temperature["file"] is not None:
        temperature["file"] = str((base / temperature["file"]).resolve())
    if temperature["files"] is not None:
        temperature["files"] = [str((base / f).resolve()) for f in temperature["files"]]
    try:
        field = temperature_field(temperature, f"{where}.temperature")
        if temperature["expression"] and temperature["kind"] != "expression":
            # an expression is checked whenever it is given, so a typo never waits for its kind
            temperature_field({**temperature, "kind": "expression"}, f"{where}.temperature")
        tables = property_tables(material, where)
    except ValueError as err:
        raise SceneError(str(err)) from None
    if temperature["kind"] != "none":
        ortho = material["orthotropic"]
        if ortho is not None and not any(ortho.get(f"alpha{k}", 0.0) for k in (1, 2, 3)):
            raise SceneError(
                f"{where}.temperature is given but {where}.material.orthotropic has alpha1 = alpha2 = alpha3 = 0: "
                "set the ply's thermal expansion coefficients"
            )
        if ortho is None and material["alpha"] == 0 and tables[1] is None:
            raise SceneError(
                f"{where}.temperature is given but {where}.material.alpha = 0: "
                "set the thermal expansion coefficient (alpha or alpha_table)"
            )
    elif any(tables):
        raise SceneError(
            f"{where}.material.{'E_table' if tables[0] else 'alpha_table'} needs a temperature "
            f"field ({where}.temperature.kind)"
        )
    if (
        field is not None
        and field.kind == "samples"
        and not field.steady
        and not (field.times[0] <= 0.0 and field.times[-1] >= horizon)
    ):
        source = "times" if temperature["files"] is not None else "file"
        raise SceneError(
            f"{where}.temperature.{source}: the times {list(field.times)} s do not cover the run: "
            f"need the first ≤ 0 and the last ≥ {horizon:g} s (the longer phase; no extrapolation "
            "in time)"
        )
    _check_table_ranges(tables, field, body["geometry"], f"{where}.temperature")
    _validate_initial_state(body, base, where)
    damping = body["damping"]
    if damping["ratio"] is not None and damping["rayleigh"] is not None:
        raise SceneError(
            f"{where}.damping: give ratio = {damping['ratio']} or rayleigh = {damping['rayleigh']}, not both"
        )
    if damping["ratio"] is not None and len(damping["ratio"]) > max(body["modes"]["count"], 1):
        raise SceneError(
            f"{where}.damping.ratio = {damping['ratio']} is not allowed: need at most one ratio "
            f"per mode ({where}.modes.count = {body['modes']['count']})"
        )
    body["loads"] = [
        _validate_load(load, f"{where}.loads[{k}]", body, parameters) for k, load in enumerate(body["loads"])
    ]
    if "loads" in body["modes"]["corrections"] and all(isinstance(load["at"], list) for load in body["loads"]):
        raise SceneError(
            f"{where}.modes.corrections = {body['modes']['corrections']}: 'loads' needs a load of "
            f"{where}.loads on a facet group or the whole body (at a point it has no "
            "finite-element load of its own)"
        )
    return body


def _check_damage(creep: dict, where: str) -> None:
    """The cross-field rules of a body's creep damage and creep units."""
    if creep["units"] != "SI" and creep["law"] not in ("norton", "none"):
        raise SceneError(
            f"{where}.creep.units = {creep['units']!r} with {where}.creep.law = {creep['law']!r}: "
            "unit conversion is available for `norton` (and the damage coefficient); give SI"
        )
    damage = creep["damage"]
    if damage["B"] is None:
        given = [k for k in ("chi", "phi", "residual") if damage[k] is not None]
        if given:
            raise SceneError(f"{where}.creep.damage.{given[0]} is given without {where}.creep.damage.B")
        return
    name = f"{where}.creep.damage"
    missing = [k for k in ("chi", "phi") if damage[k] is None]
    if missing:
        raise SceneError(f"{name}.{missing[0]}: required field is missing (with {name}.B)")
    if creep["law"] == "none":
        raise SceneError(f"{name}.B needs a creep law ({where}.creep.law): damage grows with the creep")
    if creep["k"] != 1.0:
        raise SceneError(
            f"{name} with {where}.creep.k = {creep['k']}: damage grows with the law's own creep (k = 1); "
            "the paper's k has no meaning for it"
        )
    from flexcreep.materials.damage import KachanovRabotnov

    try:
        KachanovRabotnov(**damage_fields(damage), name=name)
    except ValueError as err:
        raise SceneError(str(err)) from None


def damage_fields(damage: dict) -> dict:
    """The point model's arguments (materials.damage.KachanovRabotnov) of a damage table, B as given."""
    keys = ("B", "chi", "phi", "rupture_stress", "alpha", "beta", "critical", "on_rupture", "residual")
    return {k: damage[k] for k in keys}


def _validate_load(raw, where: str, body: dict, parameters: dict) -> dict:
    """One [[bodies.loads]] table: its fields, the site on the body, expressions that parse and,
    on a 2-D body, no components out of its plane."""
    from flexcreep.multibody.motion import parse_time_expression

    if not isinstance(raw, dict):
        raise SceneError(f"{where}: expected a table, got {raw!r}")
    load = _validate_tree(raw, prefix=LOAD, label=where + ".", fields=LOAD_FIELDS)
    check_site(load["at"], body, f"{where}.at", allow_body=True)
    if load["force"] is None and load["moment"] is None:
        raise SceneError(f"{where}: give a force, a moment or both")
    planar = body["geometry"]["kind"] == "rectangle"
    for key, out_of_plane in (("force", (2,)), ("moment", (0, 1))):
        if load[key] is None:
            continue
        for c, text in enumerate(load[key]):
            try:
                expr = parse_time_expression(text, parameters, f"{where}.{key}[{c}]")
            except ValueError as err:
                raise SceneError(str(err)) from None
            if planar and c in out_of_plane and not expr.is_zero:  # sympy 1.13: Float(0.0) != 0
                raise SceneError(
                    f"{where}.{key}[{c}] = {text!r}: a 2-D body (geometry.kind = 'rectangle') "
                    f"takes no {key} component {'xyz'[c]} (out of its plane); use 0"
                )
    return load


def check_site(site, body: dict, name: str, allow_body: bool = False) -> None:
    """A site on ``body``: a point inside its box (2-D: z = 0), a known facet group or a facet
    tag (other than the generated 1 = joint, 2 = tip only with a mesh file)."""
    from flexcreep.fem.mesh import FACET_NAMES

    g = body["geometry"]
    if isinstance(site, list):
        half = (g["height"] / 2, g["thickness"] / 2 if g["kind"] == "box" else 0.0)
        tol = 1e-9 * g["length"]
        inside = (
            len(site) == 3
            and -tol <= site[0] <= g["length"] + tol
            and abs(site[1]) <= half[0] + tol
            and abs(site[2]) <= half[1] + tol
        )
        if not inside:
            raise SceneError(
                f"{name} = {site!r} is not allowed: need [x, y, z] inside the body, 0 ≤ x ≤ "
                f"{g['length']}, |y| ≤ {half[0]}, |z| ≤ {half[1]}"
            )
        return
    names = [*FACET_NAMES, *(["body"] if allow_body else [])]
    if (isinstance(site, str) and site not in names) or (isinstance(site, int) and site < 1):
        raise SceneError(
            f"{name} = {site!r} is not allowed: need one of {', '.join(map(repr, names))}, a facet "
            "tag ≥ 1 of a mesh file or a point [x, y, z]"
        )
    if isinstance(site, int) and site not in FACET_NAMES.values() and body["mesh"]["file"] is None:
        raise SceneError(
            f"{name} = {site!r}: a generated mesh tags only the facet groups "
            f"{dict(FACET_NAMES)}; give mesh.file for other tags"
        )


def property_tables(material: dict, where: str):
    """The (E, α) PropertyTables of a validated material table (None where not given)."""
    from flexcreep.materials.thermal import PropertyTable

    return tuple(
        None if material[key] is None else PropertyTable(material[key], f"{where}.material.{key}", positive)
        for key, positive in (("E_table", True), ("alpha_table", False))
    )


def _check_table_ranges(tables, field, geometry: dict, name: str) -> None:
    """The tables must hold every temperature the field reaches, where that is known before a
    mesh exists (uniform, linear over the link's box, files: their extreme values; expressions
    are checked where they are evaluated); the α table also T_ref, where ε_th = ∫α dT starts."""
    if field is None or not any(tables):
        return
    import numpy as np

    if field.kind == "uniform":
        reached = np.array([field.value])
    elif field.kind == "linear":
        half = [geometry["length"] / 2, geometry["height"] / 2, geometry["thickness"] / 2]
        corners = np.array(
            [[half[0] + sx * half[0], sy * half[1], sz * half[2]] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
        )
        reached = field(corners[:, : 2 if geometry["kind"] == "rectangle" else 3])
    elif field.kind == "samples":
        reached = np.concatenate([values for _, values in field.samples])
    else:
        reached = np.array([])
    try:
        for table in tables:
            if table is not None and reached.size:
                table.check([reached.min(), reached.max()])
        if tables[1] is not None:
            tables[1].check([field.reference])
    except ValueError as err:
        raise SceneError(f"{name}: {err}") from None


def is_tree(scene: dict) -> bool:
    """More than one body, a free or sliding joint (prescribed or free), or a joint axis other than +z: a tree
    that is not a single driven link (which runs on the tree's fast path, multibody.system.SwingingLink)."""
    bodies = scene["bodies"]
    joint = bodies[0]["joint"]
    x, y, z = joint["axis"]
    damping = bodies[0]["damping"]
    return (
        len(bodies) > 1
        or (joint["angle"] is None and joint["rate"] is None)
        or joint["translation"] is not None
        or joint["slide_free"]
        or x != 0
        or y != 0
        or z < 0
        or bool(bodies[0]["loads"])
        or damping["ratio"] is not None
        or damping["rayleigh"] is not None
    )


def _validate_topology(scene: dict) -> None:
    names = []
    for i, body in enumerate(scene["bodies"]):
        if body["name"] in names:
            raise SceneError(f"bodies[{i}].name = {body['name']!r} is used twice; names must be unique")
        if body["parent"] != "ground" and body["parent"] not in names:
            raise SceneError(
                f"bodies[{i}].parent = {body['parent']!r} is not allowed: need 'ground' or the name "
                f"of an earlier body ({', '.join(names) or 'none yet'})"
            )
        if body["parent"] == "ground":
            if body["attach"] != "tip":
                raise SceneError(
                    f"bodies[{i}].attach = {body['attach']!r}: a body on the ground has no parent to "
                    "attach to (its joint sits at the inertial origin, moved by joint.translation)"
                )
        else:
            parent = scene["bodies"][names.index(body["parent"])]
            check_site(body["attach"], parent, f"bodies[{i}].attach")
            if body["attach"] != "tip" and parent["geometric_stiffening"]:
                raise SceneError(
                    f"bodies[{i}].attach = {body['attach']!r} with geometric_stiffening on its parent "
                    f"{body['parent']!r}: the parent's K_σ takes its children's loads at its tip-face "
                    "centre; attach at 'tip' or turn the parent's stiffening off"
                )
        if body["loads"] and body["geometric_stiffening"]:
            raise SceneError(
                f"bodies[{i}].loads with bodies[{i}].geometric_stiffening = true: the geometric "
                "stiffness of applied loads is not available in this version"
            )
        if (body["damping"]["ratio"] is not None or body["damping"]["rayleigh"] is not None) and body["modes"][
            "count"
        ] == 0:
            raise SceneError(
                f"bodies[{i}].damping with bodies[{i}].modes.count = 0: a rigid body has no deformation to damp"
            )
        names.append(body["name"])
    if not is_tree(scene):
        return
    spatial = []  # does body i move out of the x-y plane (a joint axis off ±z, or a 3-D parent)?
    for i, body in enumerate(scene["bodies"]):
        axis = body["joint"]["axis"]
        off_plane = axis[0] != 0 or axis[1] != 0
        parent = names.index(body["parent"]) if body["parent"] != "ground" else -1
        carried = parent >= 0 and (spatial[parent] or scene["bodies"][parent]["geometry"]["kind"] == "box")
        spatial.append(off_plane or carried)
        if spatial[i] and body["geometry"]["kind"] == "rectangle":
            why = (
                f"its joint.axis = {axis} is not along ±z"
                if off_plane
                else f"its parent {body['parent']!r} moves or deforms out of the x-y plane"
            )
            raise SceneError(
                f"bodies[{i}].geometry.kind = 'rectangle' (a 2-D body) cannot move in space, but "
                f"{why}: use kind = 'box' for bodies in a spatial tree"
            )
    for i, body in enumerate(scene["bodies"]):
        off_tip = [
            f"bodies[{c}].attach = {b['attach']!r}"
            for c, b in enumerate(scene["bodies"])
            if b["parent"] == body["name"] and b["attach"] != "tip"
        ]
        if body["creep"]["law"] != "none" and off_tip:
            raise SceneError(
                f"bodies[{i}].creep.law = {body['creep']['law']!r} with {', '.join(off_tip)}: a creeping "
                "body carries its children's load on its tip face (the held tree's statics), so its "
                "children must attach at 'tip'"
            )


def _validate_large(body: dict, where: str) -> None:
    """What a body of kinematics = "large" needs and cannot take in this version."""
    if body["kinematics"] != "large":
        return
    if body["coordinates"] != "nodal":
        raise SceneError(
            f"{where}.kinematics = 'large' with {where}.coordinates = {body['coordinates']!r}: large "
            "deformation needs coordinates = 'nodal' (a modal basis cannot follow a change of geometry)"
        )
    if body["geometric_stiffening"]:
        raise SceneError(
            f"{where}.geometric_stiffening = True with {where}.kinematics = 'large': a large-deformation body "
            "needs no geometric_stiffening (its tangent holds the stress stiffness of its own state)"
        )
    state = body["initial_state"]
    if any(state[k + s] is not None for k in ("strain", "stress") for s in ("", "_expressions", "_file")):
        raise SceneError(
            f"{where}.initial_state = 'given' with {where}.kinematics = 'large': an initial strain or stress "
            "in a large-deformation body is not available in this version (ε0 and σ0 are small-strain "
            "fields; their Green–Lagrange counterparts are not verified)"
        )
    if body["temperature"]["kind"] != "none" and body["material"]["plasticity"]["criterion"] == "none":
        raise SceneError(
            f"{where}.temperature.kind = {body['temperature']['kind']!r} with {where}.kinematics = 'large' and "
            f"no {where}.material.plasticity: the thermal strain of a large-deformation body acts at its "
            "points through its point material, which an elastic one has not in this version; give "
            "material.plasticity (a yield stress above the stresses reached keeps it elastic)"
        )
    if body["creep"]["law"] != "none" and body["material"]["plasticity"]["criterion"] == "none":
        raise SceneError(
            f"{where}.creep.law = {body['creep']['law']!r} with {where}.kinematics = 'large' and no "
            f"{where}.material.plasticity: an elastic nodal body creeps through its creep phase's held "
            "solve and its creep body, both small-strain, which a large-deformation body is not verified "
            "on in this version; a plastic large body creeps at its points during the dynamics (give "
            "material.plasticity: a yield stress above the stresses reached keeps it elastic)"
        )


def _validate_nodal(scene: dict) -> None:
    """What a nodal body (coordinates = "nodal") cannot take in this version, with the reason."""
    for i, body in enumerate(scene["bodies"]):
        where = f"bodies[{i}]"
        _validate_large(body, where)
        plastic = body["material"]["plasticity"]["criterion"] != "none"
        if body["coordinates"] == "modal" and plastic and body["creep"]["law"] != "none":
            _validate_nodal_creep(scene, body, where)  # the same point state as a nodal plastic body's
        if body["coordinates"] != "nodal":
            continue
        if body["modes"]["count"] == 0:
            raise SceneError(
                f"{where}.coordinates = 'nodal' with {where}.modes.count = 0: a nodal body is flexible "
                "(modes.count is the eigenmodes whose frequencies it reports, ≥ 1); a rigid body is "
                "modes.count = 0 with modal coordinates"
            )
        if body["modes"]["corrections"]:
            raise SceneError(
                f"{where}.modes.corrections = {body['modes']['corrections']} with {where}.coordinates = "
                "'nodal': its coordinates already hold every static response; drop the corrections"
            )
        points = [f"{where}.loads[{k}].at" for k, load in enumerate(body["loads"]) if isinstance(load["at"], list)]
        points += [
            f"bodies[{c}].attach"
            for c, child in enumerate(scene["bodies"])
            if child["parent"] == body["name"] and isinstance(child["attach"], list)
        ]
        if points:
            raise SceneError(
                f"{', '.join(points)}: a point of the nodal body {body['name']!r} ({where}.coordinates = "
                "'nodal') is not available in this version; use a facet group ('tip', 'joint', a tag) or "
                "'body' for loads"
            )
        if body["creep"]["law"] != "none":
            _validate_nodal_creep(scene, body, where)


def _validate_nodal_creep(scene: dict, body: dict, where: str) -> None:
    """An elastic nodal body creeps (and damages) at its points in the creep phase and during the
    dynamics (coupling.creep_bodies); a plastic one, nodal or modal (the same point state),
    creeps only as a von Mises body with isotropic hardening whose creep acts during the
    dynamics (creep and plasticity in one local solve)."""
    creep, plastic = body["creep"], body["material"]["plasticity"]
    law = f"{where}.creep.law = {creep['law']!r}"
    if plastic["criterion"] == "none":
        return
    for given, allowed, reason in (
        (
            f"{where}.material.plasticity.criterion = {plastic['criterion']!r}",
            plastic["criterion"] == "von_mises",
            "creep and plasticity share one local solve with the von Mises criterion",
        ),
        (f"{where}.creep.during_dynamics = false", creep["during_dynamics"], "its points creep during the dynamics"),
        (
            f"creep_phase.duration = {scene['creep_phase']['duration']}",
            scene["creep_phase"]["duration"] == 0,
            "the creep phase holds an elastic creeping body: the plastic point state is not in its held solve",
        ),
        (
            f"{where}.material.plasticity.kinematic_modulus = {plastic['kinematic_modulus']}",
            not plastic["kinematic_modulus"],
            "creep and plasticity share one local solve with isotropic hardening",
        ),
        (f"{where}.creep.k = {creep['k']}", creep["k"] == 1.0, "the points creep at the law's own rate (k = 1)"),
        (
            f"{where}.creep.damage.B = {creep['damage']['B']}",
            creep["damage"]["B"] is None,
            "creep damage with plasticity needs the plastic return on the effective stress σ/(1 − ω) in the damage "
            "solve, not built",
        ),
    ):
        if not allowed:
            raise SceneError(
                f"{given} with {law} on the plastic body {body['name']!r}: not available in this version ({reason})"
            )


def plasticity(body: dict, where: str):
    """The (criterion, materials.plasticity.Hardening) of a body's validated
    ``material.plasticity`` table, None if it is elastic; raises SceneError naming the field
    for what a plastic body (nodal or modal: the same point internal force) cannot take in this
    version."""
    table, key = body["material"]["plasticity"], f"{where}.material.plasticity"
    given = [k for k, v in table.items() if k != "criterion" and v not in (None, 0.0)]
    if table["criterion"] == "none":
        if given:
            raise SceneError(
                f"{key}.{given[0]} = {table[given[0]]!r} with {key}.criterion = 'none': give the yield "
                "criterion ('von_mises' or 'tresca') or drop the plasticity fields"
            )
        return None
    if body["modes"]["count"] == 0:
        raise SceneError(
            f"{key}.criterion = {table['criterion']!r} with {where}.modes.count = 0: a rigid body cannot "
            "yield; give it modes (modal plasticity) or coordinates = 'nodal'"
        )
    material = body["material"]
    for k in ("orthotropic", "laminate"):
        if material[k] is not None:
            raise SceneError(
                f"{where}.material.{k} = {material[k]!r} with {key}: not available in this version "
                "(the yield criteria are isotropic)"
            )
    if table["criterion"] == "tresca" and table["kinematic_modulus"]:
        raise SceneError(
            f"{key}.kinematic_modulus = {table['kinematic_modulus']!r} with {key}.criterion = 'tresca': not "
            "available in this version (the Tresca return has isotropic hardening only); give "
            "isotropic_modulus or curve, or criterion = 'von_mises'"
        )
    sigma_y0_table = _yield_stress_table(body, table, key, where)
    from flexcreep.materials.plasticity import Hardening

    try:
        hardening = Hardening(
            sigma_y0=table["yield_stress"],
            isotropic=table["isotropic_modulus"],
            kinematic=table["kinematic_modulus"],
            curve=table["curve"],
            sigma_y0_table=sigma_y0_table,
            name=key,
        )
    except ValueError as err:
        message = (
            str(err)
            .replace(f"{key}.sigma_y0", f"{key}.yield_stress")
            .replace(f"{key}.isotropic", f"{key}.isotropic_modulus")
        )
        raise SceneError(message) from None
    return table["criterion"], hardening


_LAW_PARAMETERS = {
    "linear": (),
    "power": ("strain_ref", "exponent"),
    "ramberg_osgood": ("reference_stress", "coefficient", "exponent"),
    "expression": ("secant",),
}


def elastic_law(body: dict, where: str):
    """The materials.nonlinear_elastic.NonlinearElastic of a body's validated
    ``material.elastic_law`` table, None for Hooke's law through K; raises SceneError naming
    the field for a missing or foreign parameter and for what the nodal body cannot take with
    it."""
    material = body["material"]
    table, key = material["elastic_law"], f"{where}.material.elastic_law"
    law = table["law"]
    given = [k for k, v in table.items() if k != "law" and v is not None]
    if law == "none":
        if given:
            raise SceneError(f"{key}.{given[0]} = {table[given[0]]!r} with {key}.law = 'none': give the law or drop it")
        return None
    needed = _LAW_PARAMETERS[law]
    for k in given:
        if k not in needed:
            raise SceneError(f"{key}.{k} = {table[k]!r} is not a parameter of {key}.law = {law!r} (it takes {needed})")
    for k in needed:
        if table[k] is None:
            raise SceneError(f"{key}.law = {law!r} needs {key}.{k}")
    if law == "ramberg_osgood" and table["exponent"] < 1.0:
        raise SceneError(
            f"{key}.exponent = {table['exponent']!r} is not allowed with law 'ramberg_osgood': need n ≥ 1 "
            "(a monotone law)"
        )
    planar = body["geometry"]["kind"] == "rectangle"
    for name, value, reason in (
        (
            f"{where}.initial_state",
            "given"
            if body["coordinates"] == "modal"
            and any(
                body["initial_state"][k + s] is not None
                for k in ("strain", "stress")
                for s in ("", "_expressions", "_file")
            )
            else None,
            "a modal body is linearised about its undeformed state (the law's tangent at ε = 0); about an "
            "initial state it would need a tangent per point: use coordinates = 'nodal'",
        ),
        (
            f"{where}.material.plasticity.criterion",
            material["plasticity"]["criterion"] if material["plasticity"]["criterion"] != "none" else None,
            "the plastic point state's elasticity is linear",
        ),
        (
            f"{where}.creep.law",
            body["creep"]["law"] if body["creep"]["law"] != "none" else None,
            "the creep state's elasticity is linear (Hooke's law with E and ν)",
        ),
        *(
            (f"{where}.material.{k}", material[k], "the law is isotropic (E, ν)")
            for k in ("orthotropic", "laminate", "E_table")
        ),
        (
            f"{where}.material.stress_state",
            "plane_strain" if planar and material["stress_state"] == "plane_strain" else None,
            "the nodal body's point strain has no ε_zz in this version; use plane stress or 3-D",
        ),
        (
            f"{where}.kinematics",
            "large" if body["kinematics"] == "large" else None,
            "a large-deformation body is St Venant–Kirchhoff",
        ),
    ):
        if value is not None:
            raise SceneError(f"{name} = {value!r} with {key}.law = {law!r}: not available in this version ({reason})")
    from flexcreep.expressions import parse
    from flexcreep.materials.nonlinear_elastic import NonlinearElastic

    try:
        secant = None if table["secant"] is None else parse(table["secant"], f"{key}.secant", ["ebar"])
        return NonlinearElastic(
            material["E"],
            material["nu"],
            law,
            strain_ref=table["strain_ref"],
            sigma0=table["reference_stress"],
            a=table["coefficient"],
            n=table["exponent"],
            secant=secant,
            name=key,
        )
    except ValueError as err:  # ExpressionError is one
        raise SceneError(str(err)) from None


def _yield_stress_table(body: dict, table: dict, key: str, where: str):
    """The σ_y0(T) PropertyTable of a plasticity table (None without ``yield_stress_table``): it
    replaces ``yield_stress``, needs a temperature field and must hold every temperature the
    field reaches where that is known before a mesh exists."""
    rows = table["yield_stress_table"]
    if rows is None:
        return None
    if table["yield_stress"] is not None:
        raise SceneError(f"{key}: give yield_stress = {table['yield_stress']} or yield_stress_table, not both")
    if body["temperature"]["kind"] == "none":
        raise SceneError(f"{key}.yield_stress_table needs a temperature field ({where}.temperature.kind)")
    from flexcreep.materials.thermal import PropertyTable

    try:
        sigma_y0 = PropertyTable(rows, f"{key}.yield_stress_table")
    except ValueError as err:
        raise SceneError(str(err)) from None
    _check_table_ranges(
        (sigma_y0, None),
        temperature_field(body["temperature"], f"{where}.temperature"),
        body["geometry"],
        f"{where}.temperature",
    )
    return sigma_y0


def _validate_rigid(scene: dict) -> None:
    """A rigid body (modes.count = 0) has nothing to stiffen or correct, and a scene must
    keep some unknown: a modal coordinate, a free joint or a free slide."""
    rigid = [i for i, body in enumerate(scene["bodies"]) if body["modes"]["count"] == 0]
    for i in rigid:
        body = scene["bodies"][i]
        for key, given in (
            ("geometric_stiffening", body["geometric_stiffening"]),
            ("modes.corrections", body["modes"]["corrections"]),
        ):
            if given:
                raise SceneError(
                    f"bodies[{i}].{key} = {given!r} with bodies[{i}].modes.count = 0: a rigid "
                    "body has no modal coordinates to stiffen or correct; give it modes or drop it"
                )
    free = any(
        (b["joint"]["angle"] is None and b["joint"]["rate"] is None) or b["joint"]["slide_free"]
        for b in scene["bodies"]
    )
    if rigid and len(rigid) == len(scene["bodies"]) and not free:
        named = ", ".join(f"bodies[{i}].modes.count = 0" for i in rigid)
        raise SceneError(
            f"{named}: with every body rigid and every joint prescribed nothing is left to "
            "solve; give a body modes (modes.count ≥ 1) or a free joint or slide"
        )


def _validate_initial_state(body: dict, base: Path, where: str) -> None:
    """One source per tensor, files relative to the scene file, read once (initial_state);
    refused with creep and in plane strain, with the reason."""
    state = body["initial_state"]
    for kind in ("strain", "stress"):
        given = [k for k in (kind, f"{kind}_expressions", f"{kind}_file") if state[k] is not None]
        if len(given) > 1:
            raise SceneError(f"{where}.initial_state: give one of {', '.join(given)}, not {len(given)}")
        if state[f"{kind}_file"] is not None:
            state[f"{kind}_file"] = str((base / state[f"{kind}_file"]).resolve())
    try:
        made = initial_state(state, f"{where}.initial_state")
    except ValueError as err:
        raise SceneError(str(err)) from None
    if made is None:
        return
    if body["creep"]["law"] != "none":
        raise SceneError(
            f"{where}.initial_state with {where}.creep.law = {body['creep']['law']!r}: the creep phase's "
            "nodal solver has no initial strain or stress in this version; drop one of them"
        )
    if body["geometry"]["kind"] == "rectangle" and body["material"]["stress_state"] == "plane_strain":
        raise SceneError(
            f"{where}.initial_state with {where}.material.stress_state = 'plane_strain': an initial state "
            "is available for plane_stress links and 3-D bodies (the plane-strain σ_zz of a general ε0 "
            "is not modelled)"
        )


def initial_state(state: dict, name: str):
    """The InitialState of a validated initial_state table (None if it gives nothing), built once
    per table and state of its files, as temperature_field: validation and the builder share it."""
    files = [state[f"{k}_file"] for k in ("strain", "stress") if state[f"{k}_file"] is not None]
    stamps = tuple(os.stat(f).st_mtime_ns if os.path.exists(f) else None for f in files)
    return _initial_state(json.dumps(state, sort_keys=True), name, stamps)


@functools.lru_cache(maxsize=64)
def _initial_state(table: str, name: str, stamps: tuple):
    from flexcreep.materials.initial_state import InitialState, TensorField

    state = json.loads(table)

    def tensor(kind: str):
        field = f"{name}.{kind}"
        if state[f"{kind}_file"] is not None:
            from flexcreep.io.fields import read_point_field

            samples = read_point_field(state[f"{kind}_file"], state[f"{kind}_field"], f"{field}_file", components=6)
            return TensorField(f"{field}_file", samples=samples)
        if state[f"{kind}_expressions"] is not None:
            return TensorField(f"{field}_expressions", expressions=state[f"{kind}_expressions"])
        if state[kind] is not None:
            return TensorField(field, values=state[kind])
        return None

    strain, stress = tensor("strain"), tensor("stress")
    if strain is None and stress is None:
        return None
    return InitialState(strain, stress, state["stress_load"])


def temperature_field(t: dict, name: str):
    """The TemperatureField of a validated temperature table (None for kind 'none'), built
    once per table and state of its files: validation and the builder share it, so a file
    is read once."""
    files = [f for f in [t.get("file"), *(t.get("files") or [])] if f is not None]
    stamps = tuple(os.stat(f).st_mtime_ns if os.path.exists(f) else None for f in files)
    return _temperature_field(json.dumps(t, sort_keys=True), name, stamps)


@functools.lru_cache(maxsize=64)
def _temperature_field(table: str, name: str, stamps: tuple):
    from flexcreep.materials.thermal import TemperatureField

    t = json.loads(table)

    if t["kind"] == "none":
        return None
    common = dict(value=t["value"], reference=t["reference"], name=name)
    if t["kind"] == "file":
        if t["file"] is None and t["files"] is None:
            raise ValueError(f"{name}.file: required by kind 'file' (or files with times)")
        from flexcreep.io.fields import read_point_field, read_point_series

        if t["files"] is None:
            times, samples = read_point_series(t["file"], t["field"], f"{name}.file")
            return TemperatureField(kind="samples", samples=samples, times=times, **common)
        if t["file"] is not None:
            raise ValueError(f"{name}: give file = {t['file']!r} or files, not both")
        if t["times"] is None or len(t["times"]) != len(t["files"]):
            raise ValueError(
                f"{name}.times = {t['times']} is not allowed: need one time per entry of "
                f"{name}.files ({len(t['files'])})"
            )
        samples = tuple(read_point_field(f, t["field"], f"{name}.files[{i}]") for i, f in enumerate(t["files"]))
        return TemperatureField(kind="samples", samples=samples, times=tuple(t["times"]), **common)
    if t["kind"] == "expression" and t["expression"] is None:
        raise ValueError(f"{name}: kind 'expression' needs {name}.expression")
    return TemperatureField(kind=t["kind"], gradient=tuple(t["gradient"]), expression=t["expression"], **common)


def _validate_tree(raw: dict, prefix: str, label: str | None = None, fields=FIELDS) -> dict:
    """Validate the ``fields`` under ``prefix`` (excluding bodies at the top level)."""
    label = prefix if label is None else label
    fields = [f for f in fields if f.path.startswith(prefix) and (prefix or not f.path.startswith(B))]
    known_sections = {f.section[len(prefix) :] for f in fields if f.section[len(prefix) :]}
    known_keys = {f.path[len(prefix) :] for f in fields}
    out: dict = {}
    flat = _flatten(raw, known_sections, label)
    for key in flat:
        if key in known_sections:
            raise SceneError(f"{label}{key} = {flat[key]!r} is not allowed: need a table")
        if key not in known_keys:
            allowed = sorted(k for k in known_keys | known_sections if _section(k) == _section(key))
            close = difflib.get_close_matches(key, known_keys | known_sections, n=1)
            hint = f"; did you mean {label}{close[0]}?" if close else ""
            raise SceneError(f"{label}{key}: unknown field (allowed here: {', '.join(allowed)}){hint}")
    for f in fields:
        key = f.path[len(prefix) :]
        value = flat.get(key, f.default)
        if value is REQUIRED:
            raise SceneError(f"{label}{key}: required field is missing ({f.doc})")
        if value is not None:
            value = _check(f, value, label + key)
        node = out
        for part in key.split(".")[:-1]:
            node = node.setdefault(part, {})
        node[key.split(".")[-1]] = copy.deepcopy(value)
    return out


def _section(key: str) -> str:
    return key.rsplit(".", 1)[0] if "." in key else ""


def _flatten(raw: dict, sections: set[str], label: str, prefix: str = "") -> dict:
    flat = {}
    for key, value in raw.items():
        path = prefix + key
        if isinstance(value, dict) and path in sections:
            flat.update(_flatten(value, sections, label, path + "."))
        else:
            flat[path] = value
    return flat


_SCALAR = {"float": (int, float), "int": (int,), "str": (str,), "bool": (bool,)}


def _check(f: Field, value, name: str):
    def fail(allowed: str):
        raise SceneError(f"{name} = {value!r} is not allowed: need {allowed}")

    if f.kind in _SCALAR:
        if (isinstance(value, bool) and f.kind != "bool") or not isinstance(value, _SCALAR[f.kind]):
            fail(f"a {f.kind}")
        if f.kind == "float":
            value = float(value)
    elif f.kind == "strs":
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            fail("a list of strings")
    elif f.kind == "site":
        number = (int, float)
        if isinstance(value, list):
            if not all(isinstance(x, number) and not isinstance(x, bool) and math.isfinite(x) for x in value):
                fail("a point [x, y, z] of finite numbers")
            value = [float(x) for x in value]
        elif isinstance(value, bool) or not isinstance(value, (str, int)):
            fail("a facet group name or tag, or a point [x, y, z]")
    elif f.kind == "exprs":
        if (
            not isinstance(value, list)
            or len(value) != 3
            or not all(isinstance(x, (str, int, float)) and not isinstance(x, bool) for x in value)
        ):
            fail("3 components, each an expression of t (a string) or a number")
        value = [x if isinstance(x, str) else repr(float(x)) for x in value]
    elif f.kind == "tables":
        if not isinstance(value, list) or not all(isinstance(x, dict) for x in value):
            fail("an array of tables")
    elif f.kind == "pairs":
        if not isinstance(value, list) or not all(
            isinstance(row, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in row)
            for row in value
        ):
            fail("a list of rows of numbers, e.g. [[300.0, 2.0e11], [600.0, 1.8e11]]")
        value = [[float(x) for x in row] for row in value]
    elif f.kind in ("floats", "ints"):
        item = (int, float) if f.kind == "floats" else (int,)
        if not isinstance(value, list) or not all(isinstance(x, item) and not isinstance(x, bool) for x in value):
            fail(f"a list of {'numbers' if f.kind == 'floats' else 'integers'}")
        if f.kind == "floats":
            value = [float(x) for x in value]
    elif f.kind == "table":
        if not isinstance(value, dict) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value.values()
        ):
            fail("a table of numbers")
        value = {k: float(v) for k, v in value.items()}
    if f.choices and value not in f.choices:
        fail("one of " + ", ".join(repr(c) for c in f.choices))
    if f.check is not None:
        allowed = f.check(value)
        if allowed:
            fail(allowed)
    return value
