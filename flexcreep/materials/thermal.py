"""Temperature fields and thermal eigenstrains (paper Eqs. 7–8, 12–15), mesh-free.

A temperature field gives T(X, t) [K] at any points; the thermal eigenstrain is
α (T − T_ref) in every normal direction (T_ref: the stress-free temperature). In Voigt
form (engineering shear) for the element models of ``elastic.py``:

* ``3d``:           α ΔT (1, 1, 1, 0, 0, 0)
* ``plane_stress``: α ΔT (1, 1, 0)           (the free ε_zz takes its own α ΔT)
* ``plane_strain``: (1 + ν) α ΔT (1, 1, 0)   (ε_zz = 0 turns the out-of-plane expansion
                                             into in-plane eigenstrain)

The thermal-shock strain of Eq. 15, ε_T = σ* α T0 with σ* = (T_av − T)/T0, is α (T_av − T)
added to the same normal components; T_av is the body's volume average of T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import sympy
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

_FUNCTIONS = ("sin", "cos", "exp", "log", "sqrt", "tanh", "Abs", "Min", "Max", "pi")
KINDS = ("uniform", "linear", "expression", "samples")
_SYMBOLS = {name: sympy.Symbol(name, real=True) for name in ("x", "y", "z", "t")}


def normal_eigenstrain(model: str, nu: float, value: np.ndarray) -> np.ndarray:
    """Voigt eigenstrain (N, ncomp) of an isotropic normal strain ``value`` (N,)."""
    value = np.asarray(value, dtype=float)
    if model == "3d":
        unit = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    elif model == "plane_stress":
        unit = np.array([1.0, 1.0, 0.0])
    elif model == "plane_strain":
        unit = (1.0 + nu) * np.array([1.0, 1.0, 0.0])
    else:
        raise ValueError(f"model = {model!r} is not allowed: need plane_stress, plane_strain or 3d")
    return value[:, None] * unit


@dataclass(frozen=True)
class TemperatureField:
    """T(X, t) [K]: ``kind`` is "uniform" (``value``), "linear" (``value`` at X = 0 plus
    ``gradient`` · X, gradient in K/m), "expression" (sympy text in x, y, z, t [m, s]) or
    "samples" (``samples`` = (points, values), e.g. read from a file; linear
    interpolation, steady). ``reference`` [K] is the stress-free temperature."""

    kind: str = "uniform"
    value: float = 293.15
    reference: float = 293.15
    gradient: tuple[float, float, float] = (0.0, 0.0, 0.0)
    expression: str | None = None
    samples: tuple[np.ndarray, np.ndarray] | None = field(default=None, compare=False, repr=False)
    name: str = "temperature"
    _compiled: object = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"{self.name}.kind = {self.kind!r} is not allowed: need {', '.join(KINDS)}")
        for key in ("value", "reference"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{self.name}.{key} = {v!r} is not allowed: need a temperature > 0 K")
        if self.kind == "expression":
            object.__setattr__(self, "_compiled", _compile(self.expression, f"{self.name}.expression"))
        if self.kind == "samples":
            object.__setattr__(self, "_compiled", _sampled(self.samples, f"{self.name}.samples"))

    @property
    def steady(self) -> bool:
        """True when T does not depend on time."""
        if self.kind != "expression":
            return True
        return _SYMBOLS["t"] not in self._compiled[0].free_symbols

    def __call__(self, X: np.ndarray, t: float = 0.0) -> np.ndarray:
        """T at points X (N, d) and time t."""
        X = np.atleast_2d(X)
        if self.kind == "uniform":
            return np.full(X.shape[0], self.value)
        if self.kind == "linear":
            return self.value + X @ np.asarray(self.gradient[: X.shape[1]])
        if self.kind == "samples":
            return self._compiled(X)
        _, fn = self._compiled
        coords = [X[:, i] if i < X.shape[1] else np.zeros(X.shape[0]) for i in range(3)]
        return np.broadcast_to(np.asarray(fn(*coords, t), dtype=float), (X.shape[0],)).copy()


def _sampled(samples, field_name):
    """Piecewise-linear interpolation of point samples (points (N, 3), values (N,)) in the
    dimensions they span; nearest sample outside their hull."""
    from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator

    if samples is None:
        raise ValueError(f"{field_name}: kind 'samples' needs (points, values)")
    points, values = (np.asarray(a, dtype=float) for a in samples)
    if len(points) != len(values) or len(points) < 4:
        raise ValueError(f"{field_name}: need at least 4 points with one value each")
    dims = [i for i in range(points.shape[1]) if np.ptp(points[:, i]) > 0]
    linear = LinearNDInterpolator(points[:, dims], values)
    nearest = NearestNDInterpolator(points[:, dims], values)

    def evaluate(X):
        Xd = np.column_stack([X[:, i] if i < X.shape[1] else np.zeros(len(X)) for i in dims])
        T = linear(Xd)
        outside = np.isnan(T)
        T[outside] = nearest(Xd[outside])
        return T

    return evaluate


def _compile(text, field_name):
    if not isinstance(text, str) or not text.strip():
        raise ValueError(f"{field_name} = {text!r} is not allowed: need an expression of x, y, z, t")
    namespace = {"Integer": sympy.Integer, "Float": sympy.Float, "Rational": sympy.Rational,
                 "Symbol": sympy.Symbol}
    local = {**{n: getattr(sympy, n) for n in _FUNCTIONS}, **_SYMBOLS}
    try:
        expr = parse_expr(text, local_dict=local, global_dict=namespace, transformations=standard_transformations)
    except Exception as err:
        raise ValueError(f"{field_name} = {text!r} is not a valid expression: {err}") from None
    unknown = {str(s) for s in getattr(expr, "free_symbols", ())} - set(_SYMBOLS)
    if unknown:
        raise ValueError(f"{field_name} = {text!r} uses unknown names {sorted(unknown)}: allowed are "
                         f"x, y, z, t and {', '.join(_FUNCTIONS)}")
    return expr, sympy.lambdify([_SYMBOLS[n] for n in "xyzt"], expr, modules="numpy")
