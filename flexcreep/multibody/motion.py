"""Prescribed joint motion θ(t) from a user expression, with θ̇ and θ̈ derived symbolically.

A scene gives either the angle θ(t) or the rate θ̇(t) (plus θ(0)); sympy integrates or
differentiates so that the three are consistent to round-off, then compiles them to
plain Python functions of a float (cheap enough for the time loop).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import sympy
from sympy.parsing.sympy_parser import parse_expr, standard_transformations

_t = sympy.Symbol("t", real=True)
#: Functions a motion expression may use (besides + - * / ** and numbers).
ALLOWED_FUNCTIONS = ("sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "atan", "Piecewise", "Min", "Max", "pi")


def parse_time_expression(text: str, parameters: dict[str, float], field: str) -> sympy.Expr:
    """Parse ``text`` as an expression of t and the named parameters; errors name ``field``."""
    names = {name: getattr(sympy, name) for name in ALLOWED_FUNCTIONS}
    symbols = {name: sympy.Symbol(name, real=True) for name in parameters}
    try:
        # Only numbers, symbols and the allowed functions exist in the namespace: any other
        # name (E, I, S, ...) becomes a plain symbol and is reported as unknown below.
        namespace = {"Integer": sympy.Integer, "Float": sympy.Float, "Rational": sympy.Rational,
                     "Symbol": sympy.Symbol}
        expr = parse_expr(text, local_dict={**names, **symbols, "t": _t}, global_dict=namespace,
                          transformations=standard_transformations)
    except Exception as err:  # sympy raises many kinds; the user needs the field and the text
        raise ValueError(f"{field} = {text!r} is not a valid expression: {err}") from None
    if not isinstance(expr, sympy.Expr):
        raise ValueError(f"{field} = {text!r} is not an expression of t")
    unknown = {str(s) for s in expr.free_symbols} - {"t"} - set(parameters)
    if unknown:
        raise ValueError(
            f"{field} = {text!r} uses unknown names {sorted(unknown)}: allowed are t, the scene's "
            f"[parameters] {sorted(parameters)} and {', '.join(ALLOWED_FUNCTIONS)}"
        )
    expr = expr.subs({symbols[k]: v for k, v in parameters.items()})
    if expr.free_symbols - {_t}:
        raise ValueError(f"{field} = {text!r} does not reduce to a function of t")
    return expr


@dataclass(frozen=True)
class PrescribedAngle:
    """θ(t), θ̇(t), θ̈(t) [rad, rad/s, rad/s²] of a prescribed revolute joint."""

    angle_expr: sympy.Expr
    angle: Callable[[float], float]
    rate: Callable[[float], float]
    acceleration: Callable[[float], float]

    @classmethod
    def from_scene(
        cls,
        *,
        angle: str | None = None,
        rate: str | None = None,
        angle0: float = 0.0,
        parameters: dict[str, float] | None = None,
        field: str = "joint.motion",
    ) -> PrescribedAngle:
        parameters = parameters or {}
        if (angle is None) == (rate is None):
            raise ValueError(f"{field}: give exactly one of 'angle' or 'rate'")
        if angle is not None:
            theta = parse_time_expression(angle, parameters, f"{field}.angle")
        else:
            tau = sympy.Symbol("tau", real=True)
            omega = parse_time_expression(rate, parameters, f"{field}.rate")
            theta = angle0 + sympy.integrate(omega.subs(_t, tau), (tau, 0, _t))
            if theta.has(sympy.Integral):
                raise ValueError(f"{field}.rate = {rate!r} has no closed-form integral: give 'angle' instead")
        theta = sympy.simplify(theta)
        derivatives = [theta, sympy.diff(theta, _t), sympy.diff(theta, _t, 2)]
        compiled = [sympy.lambdify(_t, expr, modules="math") for expr in derivatives]
        for expr, fn in zip(derivatives, compiled):
            try:
                value = float(fn(0.0))
            except (ArithmeticError, ValueError):
                value = math.nan
            if not math.isfinite(value):
                raise ValueError(f"{field}: {expr} is not finite at t = 0")
        return cls(theta, *compiled)
