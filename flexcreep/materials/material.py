"""The constitutive protocol at the quadrature points (mesh-free, numpy only).

What a body asks of the material at its ``N`` quadrature points, whatever the material
(paper Sec. II.A, Eqs. 7--8: ``eps = eps_e + eps_c (+ eps_p) + eps_th``,
``sigma = D eps_e``):

    ``Material.update(strain_total, thermal_strain, t0, t1, T) -> (stress, tangent)``
        a *trial* over the step ``[t0, t1]`` [s] from the committed state: total strain
        ``(N, n)`` at ``t1`` in the layout's point components
        (:attr:`~flexcreep.materials.tensors.StressLayout.point`, engineering shear), the
        thermal (and other eigen-) strain of the same layout (plane stress: also the full
        one, with its ``zz`` part) or ``None``, the temperature
        ``T`` [K] (scalar or ``(N,)``, or ``None``); it returns the stress [Pa] ``(N, n)``
        and the consistent tangent ``d sigma / d eps`` [Pa] ``(N, n, n)``.  Any number of
        trials may follow each other (one per global Newton iteration), each from the
        committed state; none changes it.
    ``Material.commit()``
        the last trial becomes the committed state (after the global solve converged).
    ``Material.revert()``
        the trial is dropped (a step cut); the committed state is untouched.

A material is composed of its **per-point elasticity** -- :class:`PointElasticity`:
isotropic, with a Young's modulus per point (E(T) of a table) and a constant ν; an
orthotropic or laminate elasticity is another such object giving ``D`` per point -- and
**inelastic models** on the shared scalar-Newton radial-return engine of
:mod:`flexcreep.materials.radial_return` (a :class:`~flexcreep.materials.radial_return.ReturnModel`;
creep laws today through :class:`~flexcreep.materials.radial_return.CreepReturn`, a yield
model next).  :class:`CreepState` is the creep material: isotropic point elasticity and a
creep law.  The radial return needs an isotropic elasticity (only then is the end-of-step
deviator parallel to the trial one); the creep of an orthotropic ply's or a laminate's
matrix is the general (non-radial) return of :mod:`flexcreep.materials.matrix_creep`, on the
same protocol.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any, Generic, Protocol, TypeVar, cast, overload, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import FloatArray

from . import tensors
from .creep import CreepLaw, check_temperature
from .elastic import IsotropicElastic
from .radial_return import CreepReturn, _first_bad, _fmt, plane_stress_return, substepped_return
from .tensors import StressLayout, stress_layout

__all__ = [
    "Committed",
    "CommittedState",
    "CreepSnapshot",
    "CreepState",
    "Material",
    "PointElasticity",
    "SnapshotState",
]


@runtime_checkable
class Material(Protocol):
    """The constitutive protocol at ``n_points`` quadrature points (module docstring)."""

    layout: StressLayout
    n_points: int

    def update(
        self,
        strain_total: ArrayLike,
        thermal_strain: ArrayLike | None,
        t0: float,
        t1: float,
        T: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Trial ``(stress, tangent)`` over ``[t0, t1]`` from the committed state."""
        ...

    def commit(self) -> None:
        """Make the last trial the committed state."""
        ...

    def revert(self) -> None:
        """Drop the trial; the committed state is untouched."""
        ...


class PointElasticity:
    """Isotropic elasticity at ``n_points`` points: ν of ``material``, a Young's modulus per point.

    ``modulus``: Young's modulus at each point [Pa], ``(N,)``, where it varies (e.g. E(T) of a
    table): ``G``, ``K`` and ``D`` scale with ``modulus / material.E``; ``None``:
    ``material.E`` everywhere.  :attr:`G`, :attr:`K` [Pa] are arrays ``(N,)`` or floats.
    """

    def __init__(
        self, material: IsotropicElastic, n_points: int, modulus: ArrayLike | None = None, name: str = "material"
    ) -> None:
        scale: float | FloatArray = 1.0
        if modulus is not None:
            modulus = np.asarray(modulus, dtype=np.float64)
            if modulus.shape != (n_points,) or not np.all((modulus > 0) & np.isfinite(modulus)):
                raise ValueError(f"{name}.modulus: need {n_points} finite values > 0 (Pa), got shape {modulus.shape}")
            scale = modulus / material.E
        self.material = material
        self.n_points = n_points
        self.modulus: float | FloatArray = material.E if modulus is None else modulus
        """Young's modulus [Pa] per point (or ``material.E``)."""
        self.scale = scale
        """``modulus / material.E`` per point (or 1.0)."""
        self.G = material.shear_modulus * scale
        self.K = material.bulk_modulus * scale
        self._D: dict[StressLayout, FloatArray] = {}
        self._compliance: dict[StressLayout, FloatArray] = {}
        self._compliance_scale = np.broadcast_to(1.0 / np.asarray(scale, dtype=np.float64), (n_points,))[:, None]

    def stress(self, strain: FloatArray, layout: tensors.Model) -> FloatArray:
        """``D(X) strain`` at the points in the element layout of ``layout`` [Pa], ``(N, n)``."""
        layout = stress_layout(layout)
        if layout not in self._D:
            self._D[layout] = self.material.D(layout)
        D = self._D[layout]
        sigma: FloatArray = (strain @ D.T) * np.broadcast_to(self.scale, (self.n_points,))[:, None]
        return sigma

    def elastic_strain(self, stress: FloatArray, layout: tensors.Model) -> FloatArray:
        """``D(X)^-1 stress`` of full-layout stresses (the point update's D, from G and K)."""
        full = stress_layout(layout).full_layout
        if full not in self._compliance:
            m = self.material
            D = tensors.isotropic_D(m.bulk_modulus - 2.0 * m.shear_modulus / 3.0, m.shear_modulus, full)
            self._compliance[full] = np.asarray(np.linalg.inv(D), dtype=np.float64)  # typed float64 (a no-op)
        eps: FloatArray = (stress @ self._compliance[full]) * self._compliance_scale
        return eps


@dataclass(frozen=True)
class CreepSnapshot:
    """State arrays at the points (read-only): creep strain (engineering shear; full layout,
    6 or 4 components), equivalent creep strain ``p``, stress (the layout's point
    components), ``eps_zz`` (plane stress only, else ``None``)."""

    creep_strain: FloatArray
    p: FloatArray
    stress: FloatArray
    eps_zz: FloatArray | None


def _is_count(v: object) -> bool:
    """An integer >= 1 (bool excluded)."""
    return bool(not isinstance(v, bool) and isinstance(v, (int, np.integer)) and v >= 1)


_OptionalArray = TypeVar("_OptionalArray", bound=FloatArray | None)


def _frozen(a: _OptionalArray) -> _OptionalArray:
    if a is not None:
        a.flags.writeable = False
    return a


_Committed = TypeVar("_Committed")
_Trial = TypeVar("_Trial")
_Value = TypeVar("_Value")


class CommittedState(Generic[_Committed, _Trial]):
    """The committed/trial bookkeeping of a :class:`Material` (module docstring).

    ``update`` sets ``_trial`` from ``_committed``; :meth:`commit` makes the trial's
    :meth:`_committed_of` the committed state, :meth:`revert` drops the trial (a subclass
    keeping more of a trial -- a tangent, sub-steps -- drops that too in its ``revert``, which
    commit and restore call).  The committed state is a frozen dataclass or a dict of arrays
    (its fields read as :class:`Committed` attributes), the checkpoint :meth:`snapshot` gives
    and :meth:`restore` takes; its arrays are never modified in place.  ``name`` prefixes
    the error messages.
    """

    name: str
    _committed: _Committed
    _trial: _Trial | None = None

    @property
    def trial(self) -> _Trial | None:
        """The trial state of the last update, or ``None`` (none since commit, revert or restore)."""
        return self._trial

    @property
    def has_trial(self) -> bool:
        """Whether an uncommitted trial state exists."""
        return self._trial is not None

    def _committed_of(self, trial: _Trial) -> _Committed:
        """The committed state a converged trial makes."""
        raise NotImplementedError

    def commit(self) -> None:
        """Make the trial state the committed state.  Raises ``RuntimeError`` without one."""
        if self._trial is None:
            raise RuntimeError(f"{self.name}: commit() without a trial state (call update first)")
        self._committed = self._committed_of(self._trial)
        self.revert()

    def revert(self) -> None:
        """Drop the trial state (step cut); the committed state is untouched."""
        self._trial = None

    def snapshot(self) -> _Committed:
        """The committed state (read-only arrays; e.g. for checkpoints)."""
        return self._committed

    def restore(self, saved: _Committed) -> None:
        """Make a previous :meth:`snapshot` the committed state and drop any trial: read-only
        copies of its arrays, each of the shape of the committed one (a field ``None`` in the
        committed state stays ``None``; a dict may hold other keys too, e.g. a body's)."""
        committed: Any = self._committed
        source: Any = saved

        def copy(key: str, mine: FloatArray | None) -> FloatArray | None:
            if mine is None:
                return None
            given = source[key] if isinstance(source, dict) else getattr(source, key)
            if np.shape(given) != mine.shape:
                raise ValueError(f"{self.name}: snapshot {key} of shape {np.shape(given)} != {mine.shape}")
            return _frozen(np.array(given, dtype=np.float64))

        if isinstance(committed, dict):
            restored = {key: copy(key, mine) for key, mine in committed.items()}
        else:
            restored = replace(
                committed, **{f.name: copy(f.name, getattr(committed, f.name)) for f in fields(committed)}
            )
        self._committed = cast(_Committed, restored)
        self.revert()


class SnapshotState(CommittedState[_Committed, _Committed]):
    """A :class:`CommittedState` whose trial is a state of the committed kind: commit keeps it as it is."""

    def _committed_of(self, trial: _Committed) -> _Committed:
        return trial


class Committed(Generic[_Value]):
    """A read-only attribute of a :class:`CommittedState`: the committed state's field (or
    dict entry) ``key``, by default the attribute's name."""

    def __init__(self, doc: str, key: str = "") -> None:
        self.__doc__ = doc
        self._key = key

    def __set_name__(self, owner: type, name: str) -> None:
        self._key = self._key or name

    @overload
    def __get__(self, state: None, owner: type | None = None) -> Committed[_Value]: ...
    @overload
    def __get__(self, state: CommittedState[Any, Any], owner: type | None = None) -> _Value: ...
    def __get__(self, state: CommittedState[Any, Any] | None, owner: type | None = None) -> Committed[_Value] | _Value:
        if state is None:
            return self
        committed: Any = state._committed
        value: _Value = committed[self._key] if isinstance(committed, dict) else getattr(committed, self._key)
        return value

    def __set__(self, state: CommittedState[Any, Any], value: object) -> None:
        raise AttributeError(f"{self._key} is the committed state's (read-only; restore sets a state)")


class CreepState(SnapshotState[CreepSnapshot]):
    """The creep material at ``N`` points (a :class:`Material`): point elasticity and a creep
    law on the radial-return engine, with a transactional trial/committed state.

    Parameters
    ----------
    material:
        The isotropic elastic material (``G``, ``K`` enter the update).
    modulus:
        Young's modulus at each point [Pa], ``(N,)``, where it varies (e.g. E(T) of a
        table): ``G``, ``K`` then scale with ``modulus / material.E`` (ν is constant);
        ``None``: ``material.E`` everywhere.
    law:
        A creep law from :mod:`flexcreep.materials.creep`.
    n_points:
        Number of points ``N >= 1``.
    model:
        The :class:`~flexcreep.materials.tensors.StressLayout` or its name, ``"3d"``,
        ``"plane_strain"`` or ``"plane_stress"`` (layouts in the module docstring of
        :mod:`flexcreep.materials.radial_return`).
    k:
        Dynamic-creep coefficient, ``0.5 < k <= 1`` (default 1): the creep strain
        increment is ``k`` times the law's (module docstring).
    rtol, max_iter:
        Newton tolerance (``0 < rtol <= 1e-6``) and iteration limit of the scalar solve.
    substep_tol:
        ``None`` (default): one backward-Euler step per update.  Else the tolerance of
        error-controlled sub-steps along the linearly interpolated strain,
        ``1e-8 <= substep_tol <= 0.1`` (e.g. ``1e-4``): the estimated error of each
        sub-step relative to the equivalent stress (module docstring, which also says
        when they help -- relaxation -- and when not -- primary creep under a constant
        load).
    name:
        Prefix of error messages.

    State (committed, read-only arrays): :attr:`creep_strain` (engineering shear;
    6 components for ``"3d"``, ``(xx, yy, zz, xy)`` for both 2-D models), :attr:`p`,
    :attr:`stress` (the model's stress layout) and, for plane stress, :attr:`eps_zz`.

    Protocol (:class:`Material`): :meth:`update` computes a *trial* state from the committed one (any number
    of times, e.g. once per global Newton iteration); :meth:`commit` makes the trial the
    committed state (after convergence); :meth:`revert` drops it (step cut).  The committed
    arrays are never modified in place.  With sub-steps, the first update of a step
    ``[t0, t1]`` chooses them and the later updates of the same step keep them (so that
    within a Newton iteration the update is a smooth function of the strain and the
    tangent its exact derivative); commit, revert, restore or another step choose anew.
    """

    def __init__(
        self,
        material: IsotropicElastic,
        law: CreepLaw,
        n_points: int,
        model: StressLayout | str = "3d",
        *,
        k: float = 1.0,
        rtol: float = 1e-12,
        max_iter: int = 100,
        substep_tol: float | None = None,
        name: str = "creep_state",
        modulus: ArrayLike | None = None,
    ) -> None:
        self.name = str(name)
        if not isinstance(material, IsotropicElastic):
            raise ValueError(f"{self.name}.material = {material!r} is not allowed: need an IsotropicElastic")
        if not isinstance(law, CreepLaw):
            raise ValueError(f"{self.name}.law = {law!r} is not allowed: need a CreepLaw")
        if not _is_count(n_points):
            raise ValueError(f"{self.name}.n_points = {n_points!r} is not allowed: need an integer >= 1")
        layout = stress_layout(model, f"{self.name}.model")
        kk = float(k) if not isinstance(k, bool) else math.nan
        if not (0.5 < kk <= 1.0):
            raise ValueError(f"{self.name}.k = {k!r} is not allowed: need 0.5 < k <= 1 (dynamic creep coefficient, -)")
        rt = float(rtol)
        if not (0.0 < rt <= 1e-6):
            raise ValueError(f"{self.name}.rtol = {rtol!r} is not allowed: need 0 < rtol <= 1e-6")
        if not _is_count(max_iter):
            raise ValueError(f"{self.name}.max_iter = {max_iter!r} is not allowed: need an integer >= 1")
        if substep_tol is not None:
            try:
                st = math.nan if isinstance(substep_tol, bool) else float(substep_tol)
            except (TypeError, ValueError):
                st = math.nan
            if not (1e-8 <= st <= 0.1):
                raise ValueError(
                    f"{self.name}.substep_tol = {substep_tol!r} is not allowed: need "
                    "1e-08 <= substep_tol <= 0.1 (relative stress error of a creep sub-step) "
                    "or None"
                )
            substep_tol = st
        self.substep_tol = substep_tol
        self.material = material
        self.law = law
        self.n_points = int(n_points)
        self.layout = layout
        self.k = kk
        self.rtol = rt
        self.max_iter = int(max_iter)
        self.elasticity = PointElasticity(material, self.n_points, modulus, self.name)
        self._inelastic = CreepReturn(law, kk)
        self._plane_stress = layout.out_of_plane == "stress"
        N = self.n_points
        self._n_in = len(layout.point)
        self._committed = CreepSnapshot(
            _frozen(np.zeros((N, layout.n_full))),
            _frozen(np.zeros(N)),
            _frozen(np.zeros((N, self._n_in))),
            _frozen(np.zeros(N)) if self._plane_stress else None,
        )
        self._trial_tangent: FloatArray | None = None
        self.last_iterations = 0
        self.last_substeps = 1
        self._grid: tuple[tuple[float, float], FloatArray] | None = None  # (step, sub-steps)

    # ------------------------------------------------------------------ state
    creep_strain = Committed[FloatArray]("Committed creep strain (engineering shear), ``(N, 6)`` or ``(N, 4)``.")
    p = Committed[FloatArray]("Committed equivalent creep strain ``p`` [-], ``(N,)``.")
    stress = Committed[FloatArray]("Committed stress [Pa] in the layout's point components.")
    eps_zz = Committed[FloatArray | None]("Committed out-of-plane total strain (plane stress only, else ``None``).")

    @property
    def elastic_tangent(self) -> FloatArray:
        """Elastic ``D`` of the model (6x6, 4x4 or the plane-stress 3x3) at ``material.E``
        [Pa] (a ``modulus`` field scales it point by point)."""
        m = self.material
        if self._plane_stress:
            return m.D(self.layout)
        return tensors.isotropic_D(m.bulk_modulus - 2.0 * m.shear_modulus / 3.0, m.shear_modulus, self.layout)

    def revert(self) -> None:
        """Drop the trial state (step cut) and its tangent and sub-steps; the committed state is untouched."""
        super().revert()
        self._trial_tangent = None
        self._grid = None

    # ----------------------------------------------------------------- update
    def _points_array(self, label: str, v: ArrayLike, ncomps: tuple[int, ...]) -> FloatArray:
        a = np.asarray(v, dtype=np.float64)
        N = self.n_points
        out = None
        if a.ndim in (1, 2) and a.shape[-1] in ncomps and (a.ndim == 1 or a.shape[0] in (1, N)):
            out = np.broadcast_to(a, (N, a.shape[-1]))
        if out is None:
            shapes = " or ".join(f"({N}, {nc})" for nc in ncomps)
            raise ValueError(f"{label} of shape {a.shape} is not allowed: need shape {shapes}")
        bad = ~np.all(np.isfinite(out), axis=1)
        if np.any(bad):
            i = _first_bad(bad)
            raise FloatingPointError(f"{self.name}: non-finite {label} at point {i}: {_fmt(out[i])}")
        return out

    def update(
        self,
        strain_total: ArrayLike,
        thermal_strain: ArrayLike | None,
        t0: float,
        t1: float,
        T: ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Trial update over ``[t0, t1]`` from the committed state.

        Parameters
        ----------
        strain_total:
            Total strain at the end of the step (engineering shear) in the layout's point
            components: ``(N, 6)`` for ``"3d"``, ``(N, 4)`` ``(xx, yy, zz, xy)`` for
            ``"plane_strain"``, ``(N, 3)`` ``(xx, yy, xy)`` for ``"plane_stress"``.
        thermal_strain:
            Thermal (and other eigen-) strain ``alpha (T - T_ref)``, same layout (plane
            stress: 3 or 4 components), or ``None`` for zero.  Broadcast over points.
        t0, t1:
            Step [s] since the start of creep, ``0 <= t0 <= t1`` (``t1 == t0``: elastic).
        T:
            Temperature [K], scalar or ``(N,)``; needed by Arrhenius factors or
            expressions using ``T``.

        Returns
        -------
        (stress, tangent)
            Trial stress [Pa] in the layout's point components and the consistent tangent
            ``d sigma / d eps`` [Pa], ``(N, n, n)`` (read-only arrays).

        Raises
        ------
        ValueError
            Bad shapes, times or temperatures.
        FloatingPointError
            NaN/inf input (naming the point), non-convergence, non-finite results.
        """
        N = self.n_points
        eps = self._points_array("strain_total", strain_total, (self._n_in,))
        layout = self.layout
        th_comps = (layout.n, layout.n_full) if self._plane_stress else (self._n_in,)
        th: FloatArray  # not the 2-d shape numpy 2 would infer from np.zeros
        if thermal_strain is None:
            th = np.zeros((N, layout.n_full))
        else:
            th = self._points_array("thermal_strain", thermal_strain, th_comps)
            if self._plane_stress and th.shape[1] == layout.n:  # in-plane: eps_th,zz = 0
                full = np.zeros((N, layout.n_full))
                full[:, layout.inplane] = th
                th = full
        Tarr = None
        if T is not None:
            Ta = np.broadcast_to(np.asarray(T, dtype=np.float64), (N,))
            if not np.all(np.isfinite(Ta)):
                i = _first_bad(~np.isfinite(Ta))
                raise FloatingPointError(f"{self.name}: non-finite T at point {i}: {Ta[i]!r}")
            Tarr = check_temperature(Ta, (N,))
        t0f, t1f = float(t0), float(t1)
        if not (t0f >= 0.0 and math.isfinite(t0f)):
            raise ValueError(f"t0 = {t0!r} is not allowed: need 0 <= t0 < inf (s)")
        if not (t1f >= t0f and math.isfinite(t1f)):
            raise ValueError(f"t1 = {t1!r} is not allowed: need t0 = {t0!r} <= t1 < inf (s)")

        c = self._committed
        el = self.elasticity
        common: dict[str, Any] = dict(
            G=el.G,
            K=el.K,
            inelastic=self._inelastic,
            T=Tarr,
            rtol=self.rtol,
            max_iter=self.max_iter,
            name=self.name,
            substep_tol=self.substep_tol,
        )
        # mechanical strain eps - eps_th at the start of the step, from the committed state
        mech0 = el.elastic_strain(layout.complete(c.stress), layout) + c.creep_strain
        # the sub-steps chosen by the first update of a step are kept by its later ones
        sizes = self._grid[1] if self._grid is not None and self._grid[0] == (t0f, t1f) else None
        if self._plane_stress:
            res, grid = plane_stress_return(eps, c.creep_strain, th, c.p, t0f, t1f, mech0=mech0, sizes=sizes, **common)
        else:
            res, grid = substepped_return(
                mech0, eps - th, c.creep_strain, c.p, t0f, t1f, layout=layout.full_layout, sizes=sizes, **common
            )
        self._grid = ((t0f, t1f), grid)
        self.last_iterations = res.iterations
        self.last_substeps = int(grid.shape[1])
        self._trial = CreepSnapshot(
            _frozen(c.creep_strain + res.creep_increment),
            _frozen(c.p + res.dp),
            _frozen(res.stress),
            _frozen(res.eps_zz),
        )
        assert res.tangent is not None  # both returns give the tangent
        self._trial_tangent = _frozen(res.tangent)
        return self._trial.stress, self._trial_tangent
