"""Creep of a composite's matrix: an anisotropic (Hill-type) return on orthotropic plies.

Model (docs/theory.md, "Creep of a composite's matrix"): the fibres are elastic and the
matrix creeps.  The creep strain of a ply grows along the normal of a quadratic potential in
the ply's material axes ``1, 2, 3`` (fibre, transverse, through-thickness),

    ``sbar^2 = (3/2) sigma_mᵀ H sigma_m``,  ``d eps_c = dp (3/2) H sigma_m / sbar``,

with the equivalent creep strain ``p`` growing by a creep law of
:mod:`flexcreep.materials.creep` at the equivalent stress ``sbar`` (the law's ``sigma``):
``sigma : d eps_c = sbar dp``, as for von Mises.  :func:`sun_chen_potential` is Sun & Chen's
one-parameter potential for fibrous composites (J. Compos. Mater. 23, 1989, 1009--1020),
``sbar^2 = (3/2) (sigma22^2 + 2 a66 sigma12^2)`` in plane stress: no fibre stress in it, so
a ply creeps in neither the fibre direction nor under a fibre stress.  Any other
positive-semidefinite ``H`` (von Mises' is the isotropic limit) is taken as given.

In the body axes a ply at angle ``theta`` has ``H_b = S⁻ᵀ H S⁻¹`` and ``C_b = D_b⁻¹`` (Eq. 46,
:func:`~flexcreep.materials.orthotropic.stress_rotation`).

Return (one backward-Euler step ``[t0, t1]`` per ply and point, exact for the quadratic
potential): with ``mu = dp / sbar`` the end-of-step stress solves the *linear* system

    ``(C + (3/2) mu H) sigma = e``,  ``e = eps - eps_th - eps_c,n``  (trial elastic strain)

so that only one scalar equation remains, ``r(mu) = mu sbar(mu) / k - phi(sbar(mu),
q_n + mu sbar(mu) / k) = 0`` (``phi`` the law's implicit increment, ``k`` the dynamic-creep
coefficient and ``q_n = p_n / k`` the law's own hardening variable, as in
:mod:`flexcreep.materials.radial_return`).  The direction of ``sigma`` is *not* that of the
trial stress (a general, non-radial return).  ``r(0) = -phi(sbar_tr) <= 0``; Newton on ``mu``
from 0, kept inside the bracket of the signs seen (bisection otherwise).  Consistent tangent,
from ``d sigma = A⁻¹ (d e - sbar m d mu)``, ``A = C + (3/2) mu H``, ``m = (3/2) H sigma / sbar``:

    ``d sigma / d eps = A⁻¹ + (a sbar / r') g gᵀ``,  ``g = A⁻¹ m``,

``a = (1 - phi_q) mu / k - phi_s``, ``r' = (1 - phi_q) sbar / k - a sbar mᵀ g`` (symmetric).

Layouts: ``"3d"`` (6 components) and ``"plane_stress"`` (``sigma_zz = tau_yz = tau_xz = 0``:
the in-plane stress is the unknown, ``eps_zz`` follows from the compliance and the creep
strain).  A laminate (Eq. 45) carries one state per ply at the common strain; its stress
and tangent are the thickness-weighted means of the plies', its element eigenstrain the one
whose eigenstress is the plies' mean, ``D⁻¹ sum_k t_k/h D_k eps_c,k``.  Its thermal strain
is ``ΔT`` times its expansion (the plies' mean eigenstress, CLT's ``N_T / A``); each ply takes
its own ``α_k ΔT``, so the plies carry the residual stresses of their mismatched expansion
and creep under them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from flexcreep._typing import FloatArray

from .creep import CreepLaw, check_temperature
from .material import Committed, SnapshotState, _frozen, _is_count
from .orthotropic import Laminate, OrthotropicElastic, rotation_z, stress_rotation
from .radial_return import _first_bad, _fmt
from .tensors import StressLayout, stress_layout

__all__ = ["MatrixCreepSnapshot", "MatrixCreepState", "sun_chen_potential"]

_SHEAR_OUT = np.array([3, 4])  # (yz, xz) of the 6-component layout
_IN_PLANE6 = np.array([0, 1, 2, 5])  # (xx, yy, zz, xy): the 2-D full layout in the 6 components
_ROUND_OFF = 1e-12  # an equivalent stress below this fraction of the stress is round-off: no creep


def sun_chen_potential(a66: float, name: str = "creep.a66") -> FloatArray:
    """Sun & Chen's ``H`` (6x6, material axes ``11, 22, 33, 23, 13, 12``, stress-like Voigt):
    ``sigma_mᵀ H sigma_m = (sigma22 - sigma33)^2 + 4 sigma23^2 + 2 a66 (sigma12^2 + sigma13^2)``.

    Its plane-stress form is their ``sigma22^2 + 2 a66 sigma12^2``; the 3-D extension is
    transversely isotropic about the fibre and volume-preserving in the 2-3 plane (a pure
    23-shear equals the equal-and-opposite 22/33 stresses turned by 45 degrees).  ``a66``
    [-] is fitted to off-axis tests (1.5 for AS4/PEEK in Sun & Chen)."""
    v = math.nan if isinstance(a66, bool) else float(a66)
    if not (v > 0.0 and math.isfinite(v)):
        raise ValueError(f"{name} = {a66!r} is not allowed: need 0 < a66 < inf (Sun & Chen's shear coefficient, -)")
    H = np.zeros((6, 6))
    H[1, 1] = H[2, 2] = 1.0
    H[1, 2] = H[2, 1] = -1.0
    H[3, 3] = 4.0
    H[4, 4] = H[5, 5] = 2.0 * v
    return H


@dataclass(frozen=True)
class MatrixCreepSnapshot:
    """State arrays at the points (read-only): the plies' creep strains ``(N, K, n_full)``
    (engineering shear, full layout), the plies' equivalent creep strains ``ply_p``
    ``(N, K)``, their largest ``p`` ``(N,)``, the laminate's (mean) stress ``(N, n)``, and in
    plane stress the plies' ``eps_zz`` ``(N, K)`` (else ``None``)."""

    creep_strain: FloatArray
    ply_p: FloatArray
    p: FloatArray
    stress: FloatArray
    eps_zz: FloatArray | None


class _Ply:
    """What the return needs of one ply in the body axes, restricted to the layout."""

    def __init__(self, ply: OrthotropicElastic, angle: float, H: FloatArray, layout: StressLayout) -> None:
        S = stress_rotation(rotation_z(angle))
        S_inv = np.linalg.inv(S)
        D6 = ply.D3(angle)
        C6 = np.linalg.inv(D6)
        H6 = S_inv.T @ H @ S_inv
        stress_comps = np.arange(6) if layout.out_of_plane == "none" else np.array([0, 1, 5])
        full_comps = np.arange(6) if layout.out_of_plane == "none" else _IN_PLANE6
        self.C = C6[np.ix_(stress_comps, stress_comps)]
        self.D = np.linalg.inv(self.C)  # plane stress: the condensed Q̄ of the ply
        self.H = H6[np.ix_(stress_comps, stress_comps)]
        self.flow = H6[np.ix_(full_comps, stress_comps)]  # rows of the full creep strain
        self.C_zz = C6[2, stress_comps]
        self.alpha = np.linalg.solve(S.T, [*ply.alpha, 0.0, 0.0, 0.0])[full_comps]  # per kelvin, a strain: S⁻ᵀ
        # C and H diagonalised together (C = L Lᵀ, L⁻¹ H L⁻ᵀ = Q Λ Qᵀ, W = L⁻ᵀ Q): Wᵀ C W = I and
        # Wᵀ H W = Λ, so (C + t H)⁻¹ = W (I + t Λ)⁻¹ Wᵀ in closed form for every t
        L_inv = np.linalg.inv(np.linalg.cholesky(self.C))
        lam, Q = np.linalg.eigh(L_inv @ self.H @ L_inv.T)
        self.modes = L_inv.T @ Q
        self.modal_H = np.maximum(lam, 0.0)  # H is positive semidefinite: round-off below 0 is 0


class MatrixCreepState(SnapshotState[MatrixCreepSnapshot]):
    """Matrix creep of an orthotropic ply or a laminate at ``N`` points (a
    :class:`~flexcreep.materials.material.Material`; module docstring).

    Parameters
    ----------
    material:
        An :class:`~flexcreep.materials.orthotropic.OrthotropicElastic` ply (at its angle) or a
        :class:`~flexcreep.materials.orthotropic.Laminate` (each ply at its own angle).
    law:
        The matrix creep law (:mod:`flexcreep.materials.creep`), of the equivalent stress.
    n_points:
        Number of points ``N >= 1``.
    model:
        ``"3d"`` or ``"plane_stress"``.
    potential:
        ``H`` (6x6, material axes, symmetric positive semidefinite, no coupling of the
        transverse shears ``23, 13`` to ``11, 22, 33, 12``), e.g. :func:`sun_chen_potential`.
    k, rtol, max_iter, name:
        As :class:`~flexcreep.materials.material.CreepState` (``k`` the dynamic-creep
        coefficient, ``0.5 < k <= 1``).

    Protocol: :meth:`update` (a trial from the committed state), :meth:`commit`,
    :meth:`revert`; :meth:`snapshot` / :meth:`restore` for checkpoints.  :attr:`p` is the
    largest of the plies' equivalent creep strains at each point; :attr:`eigenstrain` the
    element-layout eigenstrain of the committed creep strains (module docstring).
    """

    def __init__(
        self,
        material: OrthotropicElastic | Laminate,
        law: CreepLaw,
        n_points: int,
        model: StressLayout | str,
        potential: ArrayLike,
        *,
        k: float = 1.0,
        rtol: float = 1e-12,
        max_iter: int = 200,
        name: str = "matrix_creep",
    ) -> None:
        self.name = str(name)
        if not isinstance(material, (OrthotropicElastic, Laminate)):
            raise ValueError(
                f"{self.name}.material = {material!r} is not allowed: need an orthotropic ply or a laminate"
            )
        if not isinstance(law, CreepLaw):
            raise ValueError(f"{self.name}.law = {law!r} is not allowed: need a CreepLaw")
        if not _is_count(n_points):
            raise ValueError(f"{self.name}.n_points = {n_points!r} is not allowed: need an integer >= 1")
        layout = stress_layout(model, f"{self.name}.model")
        if layout.out_of_plane == "strain":
            raise ValueError(f"{self.name}.model = 'plane_strain' is not allowed: need '3d' or 'plane_stress'")
        kk = float(k) if not isinstance(k, bool) else math.nan
        if not (0.5 < kk <= 1.0):
            raise ValueError(f"{self.name}.k = {k!r} is not allowed: need 0.5 < k <= 1 (dynamic creep coefficient, -)")
        if not (0.0 < float(rtol) <= 1e-6):
            raise ValueError(f"{self.name}.rtol = {rtol!r} is not allowed: need 0 < rtol <= 1e-6")
        if not _is_count(max_iter):
            raise ValueError(f"{self.name}.max_iter = {max_iter!r} is not allowed: need an integer >= 1")
        H = np.asarray(potential, dtype=np.float64)
        if (
            H.shape != (6, 6)
            or not np.all(np.isfinite(H))
            or not np.allclose(H, H.T, rtol=0.0, atol=1e-12 * abs(H).max())
        ):
            raise ValueError(f"{self.name}.potential: need a finite symmetric 6x6 H, got shape {H.shape}")
        if np.linalg.eigvalsh(H).min() < -1e-12 * abs(H).max() or not abs(H).max() > 0.0:
            raise ValueError(f"{self.name}.potential: need H positive semidefinite and not zero")
        if np.any(H[np.ix_(_SHEAR_OUT, _IN_PLANE6)] != 0.0):
            raise ValueError(f"{self.name}.potential: H couples the transverse shears 23, 13 to 11, 22, 33, 12")
        self.material = material
        self.law = law
        self.n_points = int(n_points)
        self.layout = layout
        self.k = kk
        self.rtol = float(rtol)
        self.max_iter = int(max_iter)
        self.potential = H
        if isinstance(material, Laminate):
            plies = [(p.material, p.angle) for p in material.plies]
            self.fractions = material.fractions
        else:
            plies = [(material, material.angle)]
            self.fractions = np.ones(1)
        self._plies = [_Ply(m, angle, H, layout) for m, angle in plies]
        # a laminate's thermal strain is ΔT times its expansion: each ply takes its own α_k ΔT
        self._expansion = material.expansion(layout) if isinstance(material, Laminate) else None
        self._D_mean = np.einsum("k,kij->ij", self.fractions, np.array([p.D for p in self._plies]))
        self._plane_stress = layout.out_of_plane == "stress"
        N, K = self.n_points, len(self._plies)
        self._n = len(layout.point)
        self._committed = MatrixCreepSnapshot(
            _frozen(np.zeros((N, K, layout.n_full))),
            _frozen(np.zeros((N, K))),
            _frozen(np.zeros(N)),
            _frozen(np.zeros((N, self._n))),
            _frozen(np.zeros((N, K))) if self._plane_stress else None,
        )
        self.last_iterations = 0

    # ------------------------------------------------------------------ state
    creep_strain = Committed[FloatArray]("Committed creep strain of each ply, ``(N, K, n_full)``.")
    p = Committed[FloatArray]("Committed largest equivalent creep strain of the plies, ``(N,)``.")
    stress = Committed[FloatArray]("Committed (laminate-mean) stress [Pa] in the layout's point components.")

    @property
    def eigenstrain(self) -> FloatArray:
        """The element-layout eigenstrain of the committed creep strains (:meth:`eigenstrain_of`)."""
        return self.eigenstrain_of(self.creep_strain)

    def eigenstrain_of(self, creep_strain: FloatArray) -> FloatArray:
        """The element-layout eigenstrain ``(N, n)`` of the plies' creep strains ``(N, K, n_full)``:
        ``D⁻¹ sum_k t_k/h D_k eps_c,k`` (a single ply: its creep strain's element part)."""
        inplane = self.layout.inplane
        eigenstress = sum(
            f * creep_strain[:, j, inplane] @ ply.D.T for j, (f, ply) in enumerate(zip(self.fractions, self._plies))
        )
        eps: FloatArray = np.linalg.solve(self._D_mean, np.asarray(eigenstress).T).T
        return eps

    # ----------------------------------------------------------------- update
    def _points(self, label: str, v: ArrayLike, ncomps: tuple[int, ...]) -> FloatArray:
        a = np.asarray(v, dtype=np.float64)
        N = self.n_points
        if not (a.ndim in (1, 2) and a.shape[-1] in ncomps and (a.ndim == 1 or a.shape[0] in (1, N))):
            shapes = " or ".join(f"({N}, {nc})" for nc in ncomps)
            raise ValueError(f"{label} of shape {a.shape} is not allowed: need shape {shapes}")
        out = np.broadcast_to(a, (N, a.shape[-1]))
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
        """Trial ``(stress, tangent)`` over ``[t0, t1]`` from the committed state (arguments
        and errors as :meth:`flexcreep.materials.material.CreepState.update`)."""
        N, n, layout = self.n_points, self._n, self.layout
        eps = self._points("strain_total", strain_total, (n,))
        th_full: FloatArray = np.zeros((N, layout.n_full))
        if thermal_strain is not None:
            th = self._points("thermal_strain", thermal_strain, (n, layout.n_full))
            if th.shape[1] == layout.n_full:
                th_full = th
            else:
                th_full[:, layout.inplane] = th
        Tarr = None
        if T is not None:
            Ta = np.broadcast_to(np.asarray(T, dtype=np.float64), (N,))
            if not np.all(np.isfinite(Ta)):
                raise FloatingPointError(f"{self.name}: non-finite T at point {_first_bad(~np.isfinite(Ta))}")
            Tarr = check_temperature(Ta, (N,))
        t0f, t1f = float(t0), float(t1)
        if not (t0f >= 0.0 and math.isfinite(t0f)):
            raise ValueError(f"t0 = {t0!r} is not allowed: need 0 <= t0 < inf (s)")
        if not (t1f >= t0f and math.isfinite(t1f)):
            raise ValueError(f"t1 = {t1!r} is not allowed: need t0 = {t0!r} <= t1 < inf (s)")
        c = self._committed
        thermal = self._ply_thermal(th_full)
        creep, ply_p = np.empty_like(c.creep_strain), np.empty_like(c.ply_p)
        stress, tangent = np.zeros((N, n)), np.zeros((N, n, n))
        eps_zz = None if c.eps_zz is None else np.empty_like(c.eps_zz)
        self.last_iterations = 0
        for j, (f, ply) in enumerate(zip(self.fractions, self._plies)):
            e = eps - thermal[j][:, layout.inplane] - c.creep_strain[:, j, layout.inplane]
            sigma, mu, D_alg = self._return(ply, e, c.ply_p[:, j], t0f, t1f, Tarr)
            sbar = self._sbar(ply, sigma)
            creep[:, j] = c.creep_strain[:, j] + 1.5 * mu[:, None] * (sigma @ ply.flow.T)
            ply_p[:, j] = c.ply_p[:, j] + mu * sbar
            stress += f * sigma
            tangent += f * D_alg
            if eps_zz is not None:
                eps_zz[:, j] = sigma @ ply.C_zz + creep[:, j, 2] + thermal[j][:, 2]
        if not (np.all(np.isfinite(stress)) and np.all(np.isfinite(tangent))):
            i = _first_bad(~(np.all(np.isfinite(stress), axis=1) & np.all(np.isfinite(tangent), axis=(1, 2))))
            raise FloatingPointError(f"{self.name}: non-finite stress or tangent at point {i}")
        self._trial = MatrixCreepSnapshot(
            _frozen(creep), _frozen(ply_p), _frozen(ply_p.max(axis=1)), _frozen(stress), _frozen(eps_zz)
        )
        return self._trial.stress, _frozen(tangent)

    def _ply_thermal(self, th_full: FloatArray) -> list[FloatArray]:
        """Each ply's thermal strain (full layout): a ply's the given one; in a laminate, whose
        given strain is ``ΔT x`` (``x`` its expansion, coupling.eigenstrains), ``α_k ΔT`` of
        each ply -- the plies' residual stresses of their mismatched expansion."""
        if self._expansion is None:
            return [th_full]
        x = self._expansion
        given = th_full[:, self.layout.inplane]
        dT = given @ x / (x @ x) if x @ x > 0.0 else np.zeros(len(given))
        off = np.abs(given - dT[:, None] * x).max(axis=1)
        bad = off > 1e-9 * np.maximum(np.abs(given).max(axis=1), 1e-300)
        if np.any(bad):
            i = _first_bad(bad)
            raise ValueError(
                f"{self.name}: thermal_strain {_fmt(given[i])} at point {i} is not allowed: a laminate needs "
                f"ΔT times its expansion {_fmt(x)} (each ply then takes its own α ΔT)"
            )
        return [dT[:, None] * ply.alpha for ply in self._plies]

    @staticmethod
    def _sbar(ply: _Ply, sigma: FloatArray) -> FloatArray:
        q = np.einsum("pi,ij,pj->p", sigma, ply.H, sigma)
        sbar: FloatArray = np.sqrt(1.5 * np.maximum(q, 0.0))
        return sbar

    def _return(
        self, ply: _Ply, e: FloatArray, p_n: FloatArray, t0: float, t1: float, T: FloatArray | None
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(sigma, mu, tangent)`` of one ply at all points (module docstring), in the ply's
        modal coordinates (:class:`_Ply`): with ``ê = Wᵀ e`` and ``d = 1 / (1 + (3/2) mu Λ)``,
        ``sigma = W (d ê)``, ``sigmaᵀ H sigma = Σ Λ (d ê)²``, ``g = W ((3/2) d Λ d ê / sbar)``."""
        N, n, k = e.shape[0], e.shape[1], self.k
        W, lam = ply.modes, ply.modal_H
        sigma = e @ ply.D.T
        mu = np.zeros(N)
        tangent = np.broadcast_to(ply.D, (N, n, n)).copy()
        q_n = p_n / k
        sbar_tr = self._sbar(ply, sigma)
        Tsel = (lambda idx: None) if T is None else (lambda idx: T[idx])
        phi_tr = self.law.increment(sbar_tr, q_n, t0, t1, T, p0=q_n)[0] if t1 > t0 else np.zeros(N)
        # a trial sbar at the round-off of the stress (e.g. of a pure fibre stress) is zero
        active = np.flatnonzero((phi_tr > 0.0) & (sbar_tr > _ROUND_OFF * np.abs(sigma).max(axis=1)))
        if active.size == 0:
            return sigma, mu, tangent
        e_modal, qa = e[active] @ W, q_n[active]
        m_a = np.zeros(active.size)  # mu of the active points
        lo, hi = np.zeros(active.size), np.full(active.size, np.inf)
        todo = np.arange(active.size)
        explicit = k * phi_tr[active] / sbar_tr[active]  # mu of the explicit (forward-Euler) step
        for iteration in range(1, self.max_iter + 1):
            mu_t = m_a[todo]
            d = 1.0 / (1.0 + 1.5 * mu_t[:, None] * lam)
            s_modal = d * e_modal[todo]
            sb = np.sqrt(1.5 * np.maximum(s_modal**2 @ lam, 0.0))
            x = mu_t * sb / k
            phi, phi_s, phi_q = self.law.increment(sb, qa[todo] + x, t0, t1, Tsel(active[todo]), p0=qa[todo])
            r = x - phi
            g_modal = 1.5 * d * lam * s_modal / sb[:, None]  # g = A⁻¹ m = W g_modal, m = (3/2) H sigma / sbar
            m_g = 1.5 * np.einsum("pi,pi->p", g_modal, lam * s_modal) / sb  # mᵀ g
            a = (1.0 - phi_q) * mu_t / k - phi_s
            dr = (1.0 - phi_q) * sb / k - a * sb * m_g
            lo[todo] = np.where(r < 0.0, mu_t, lo[todo])
            hi[todo] = np.where(r > 0.0, mu_t, hi[todo])
            step = r / dr
            new = mu_t - step
            outside = ~((new > lo[todo]) & (new < hi[todo])) | ~np.isfinite(new)
            grow = np.where(lo[todo] > 0.0, 2.0 * lo[todo], explicit[todo])
            bisect = np.where(np.isfinite(hi[todo]), 0.5 * (lo[todo] + hi[todo]), grow)
            new = np.where(outside, bisect, new)
            done = (np.abs(r) <= self.rtol * np.maximum(x, phi)) | (np.abs(new - mu_t) <= 1e-15 * mu_t)
            if np.any(~np.isfinite(r)):
                j = _first_bad(~np.isfinite(r))
                raise FloatingPointError(
                    f"{self.name}: non-finite creep residual at point {active[todo[j]]} (mu = dp/sbar = {mu_t[j]!r})"
                )
            # the converged points keep their evaluation at mu_t: stress and tangent there
            idx = active[todo[done]]
            mu[idx] = mu_t[done]
            sigma[idx] = s_modal[done] @ W.T
            g = g_modal[done] @ W.T
            tangent[idx] = (W * d[done][:, None, :]) @ W.T + ((a * sb / dr)[done])[:, None, None] * (
                g[:, :, None] * g[:, None, :]
            )
            m_a[todo] = new
            todo = todo[~done]
            self.last_iterations = max(self.last_iterations, iteration)
            if todo.size == 0:
                return sigma, mu, tangent
        i = active[todo[0]]
        raise FloatingPointError(
            f"{self.name}: matrix-creep return did not converge in {self.max_iter} iterations at point {i} "
            f"(trial equivalent stress {sbar_tr[i]!r} Pa, p = {p_n[i]!r}, t0 = {t0!r}, t1 = {t1!r})"
        )
