"""The single driven link's time step as one compiled kernel (numba).

``CompiledLink`` is ``SwingingLink`` (multibody.system) whose generalized-α step — the
per-step matrices, the residual, the iteration matrix and its one correction (the link's
residual is affine in q̈: GeneralizedAlpha._solve_affine), and the probe values of the new
state (joint force and torque, energies) — is one call of the numba kernel ``link_step``: a
step then costs microseconds instead of the Python path's ~100 (benchmarks/core.py). The
Python path (SwingingLink with GeneralizedAlpha.step) stays the reference: the same scenes give the same probes to 1e-12
of each column's peak (tests/multibody/test_compiled.py). The kernels are cached on disk
(``cache=True``: next to this file, or where NUMBA_CACHE_DIR says), so only the first run
after an install compiles them (scripts/setup.sh warms the cache).

The joint motion θ(t), θ̇(t), θ̈(t) and the eigenstrain load f_T(t) are Python functions of
the scene: they are evaluated once per step, at the new time, and handed to the kernel.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, cast

import numpy as np
from numba import float64, int64, njit, void

from flexcreep._typing import FloatArray, IndexArray
from flexcreep.multibody.integrators import GeneralizedAlpha, State
from flexcreep.multibody.reduced_body import ReducedBody
from flexcreep.multibody.system import ModalLoad, ProbeState, SwingingLink

if TYPE_CHECKING:
    from flexcreep.multibody.tree import JointMotion, TreeBody

#: kernel status codes
CONVERGED, NOT_FINITE, SINGULAR = 0, 1, 2
#: the per-link matrix stack handed to the kernels (K_AX, K_AX + 1, K_AX + 2: K_σ of a_x, a_y, a_z)
M_, K_, G_, H_, K_ALPHA, K_OMEGA2, K_AX = range(7)
#: the vector stack: the unit-θ̈ and unit-θ̇² rigid loads, then the rows of C
LOAD_Z, LOAD_ZZ, C_X = 0, 1, 2
#: the link's constants: gravity (inertial), ∫X dm, J_xx + J_yy, mass, whether gravity stiffens
GRAVITY_, S_, INERTIA0, MASS, STIFFENS = 0, 3, 6, 7, 8
#: the probe values a kernel writes: joint torque, joint force (F_x, F_y, F_z), energies
TORQUE, FORCE, KINETIC, STRAIN, GRAVITY = 0, 1, 4, 5, 6
N_PROBES = 7

# The kernels are plain loops over preallocated rows: at a few modes, numpy calls (each
# allocating its result) and BLAS would cost more than the arithmetic.

_V, _A2, _A3 = float64[::1], float64[:, ::1], float64[:, :, ::1]  # contiguous float arrays of 1, 2, 3 dimensions


@njit(cache=True)
def _dot(A: FloatArray, i: int, x: FloatArray) -> float:
    acc = 0.0
    for j in range(x.size):
        acc += A[i, j] * x[j]
    return acc


@njit(cache=True)
def _norm(x: FloatArray) -> float:
    return math.sqrt(x @ x)


@njit(cache=True)
def _gravity_body(consts: FloatArray, angle: float, g: FloatArray) -> None:
    c, s = math.cos(angle), math.sin(angle)
    gx, gy, gz = consts[GRAVITY_], consts[GRAVITY_ + 1], consts[GRAVITY_ + 2]
    g[0], g[1], g[2] = c * gx + s * gy, -s * gx + c * gy, gz


@njit(cache=True)
def _step_terms(
    mats: FloatArray,
    vecs: FloatArray,
    consts: FloatArray,
    rate: float,
    accel: float,
    g: FloatArray,
    f: FloatArray,
    damping: FloatArray,
    stiff: FloatArray,
    load: FloatArray,
) -> None:
    """SwingingLink.residual's terms at one time: the damping 2θ̇G, the stiffness, the load."""
    n = load.size
    rate2 = rate * rate
    stiffens = consts[STIFFENS] != 0.0
    for i in range(n):
        for j in range(n):
            damping[i, j] = (2.0 * rate) * mats[G_, i, j]
            k = mats[K_, i, j] + accel * (mats[G_, i, j] + mats[K_ALPHA, i, j])
            k += rate2 * (mats[H_, i, j] + mats[K_OMEGA2, i, j])
            if stiffens:
                k -= g[0] * mats[K_AX, i, j] + g[1] * mats[K_AX + 1, i, j] + g[2] * mats[K_AX + 2, i, j]
            stiff[i, j] = k
        Ctg = g[0] * vecs[C_X, i] + g[1] * vecs[C_X + 1, i] + g[2] * vecs[C_X + 2, i]
        load[i] = accel * vecs[LOAD_Z, i] + rate2 * vecs[LOAD_ZZ, i] - Ctg - f[i]


@njit(cache=True)
def _states(affine: FloatArray, c: float, hhb: float, hg: float, qdd: FloatArray, q: FloatArray, v: FloatArray) -> None:
    """The step's affine map q̈ → (q, q̇) (GeneralizedAlpha.step); ``affine`` = the known
    parts of a, q, q̇."""
    for i in range(qdd.size):
        a = affine[0, i] + c * qdd[i]
        q[i] = affine[1, i] + hhb * a
        v[i] = affine[2, i] + hg * a


@njit(cache=True)
def _residual(
    M: FloatArray,
    damping: FloatArray,
    stiff: FloatArray,
    load: FloatArray,
    q: FloatArray,
    v: FloatArray,
    qdd: FloatArray,
    R: FloatArray,
) -> None:
    for i in range(R.size):
        R[i] = _dot(M, i, qdd) + _dot(damping, i, v) + _dot(stiff, i, q) + load[i]


@njit(cache=True)
def _lu(A: FloatArray, pivots: IndexArray) -> bool:
    """A = P L U in place (partial pivoting); False if a pivot is zero (singular)."""
    n = A.shape[0]
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        pivots[k] = p
        if A[p, k] == 0.0:
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        for i in range(k + 1, n):
            A[i, k] /= A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= A[i, k] * A[k, j]
    return True


@njit(cache=True)
def _lu_solve(LU: FloatArray, pivots: IndexArray, b: FloatArray, x: FloatArray) -> None:
    n = b.size
    x[:] = b
    for k in range(n):
        p = pivots[k]
        x[k], x[p] = x[p], x[k]
    for i in range(n):
        for j in range(i):
            x[i] -= LU[i, j] * x[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= LU[i, j] * x[j]
        x[i] /= LU[i, i]


@njit(cache=True)
def _probes(
    mats: FloatArray,
    vecs: FloatArray,
    consts: FloatArray,
    g: FloatArray,
    rate: float,
    accel: float,
    f: FloatArray,
    q: FloatArray,
    v: FloatArray,
    qdd: FloatArray,
    out: FloatArray,
) -> None:
    """SwingingLink.diagnostics into ``out`` (the N_PROBES values)."""
    n = q.size
    C = vecs[C_X : C_X + 3]
    first = np.empty(3)  # ∫w dm
    Cv, Cqdd = np.empty(3), np.empty(3)
    for a in range(3):
        first[a] = consts[S_ + a] + _dot(C, a, q)
        Cv[a], Cqdd[a] = _dot(C, a, v), _dot(C, a, qdd)
    qHq = ZZq = r_qdd = r_v = sv = Mvv = Kqq = fq = 0.0
    for i in range(n):
        Hq = _dot(mats[H_], i, q)
        r = vecs[LOAD_Z, i] + _dot(mats[G_], i, q)  # r = p + G η
        qHq += q[i] * Hq
        ZZq += vecs[LOAD_ZZ, i] * q[i]
        r_qdd += r * qdd[i]
        r_v += r * v[i]
        sv += (vecs[LOAD_ZZ, i] + Hq) * v[i]
        Mvv += v[i] * _dot(mats[M_], i, v)
        Kqq += q[i] * _dot(mats[K_], i, q)
        fq += f[i] * q[i]
    inertia = consts[INERTIA0] - 2.0 * ZZq - qHq  # ∫|w_⊥|² dm
    zx, zy = -first[1], first[0]  # ẑ × ∫w dm
    mass, rate2 = consts[MASS], rate * rate
    out[TORQUE] = r_qdd - 2.0 * rate * sv + accel * inertia - (zx * g[0] + zy * g[1])
    out[FORCE] = Cqdd[0] - 2.0 * rate * Cv[1] + accel * zx - rate2 * first[0] - mass * g[0]
    out[FORCE + 1] = Cqdd[1] + 2.0 * rate * Cv[0] + accel * zy - rate2 * first[1] - mass * g[1]
    out[FORCE + 2] = Cqdd[2] - mass * g[2]
    out[KINETIC] = 0.5 * rate2 * inertia + rate * r_v + 0.5 * Mvv
    out[STRAIN] = 0.5 * Kqq - fq
    out[GRAVITY] = -(g[0] * first[0] + g[1] * first[1] + g[2] * first[2])


@njit(int64(_A3, _A2, _V, _V, _V, _V, _V, _V, _V, _V, _A2, _V), cache=True)
def link_step(
    mats: FloatArray,
    vecs: FloatArray,
    consts: FloatArray,
    alpha: FloatArray,
    q0: FloatArray,
    v0: FloatArray,
    qdd0: FloatArray,
    a0: FloatArray,
    motion: FloatArray,
    f: FloatArray,
    out: FloatArray,
    probes: FloatArray,
) -> int:
    """One generalized-α step of the link from (q, q̇, q̈, a) to the rows of ``out``, and the
    probe values of the new state into ``probes``. ``alpha`` = (h, α_m, α_f, β, γ);
    ``motion`` = (θ, θ̇, θ̈) at the new time, ``f`` = f_T there. Returns the status."""
    h, am, af, beta, gamma = alpha[0], alpha[1], alpha[2], alpha[3], alpha[4]
    n = q0.size
    c = (1 - af) / (1 - am)
    hhb, hg = h * h * beta, h * gamma
    affine = np.empty((4, n))  # the known parts of a, q, q̇ at t + h; the load
    for i in range(n):
        affine[0, i] = (af * qdd0[i] - am * a0[i]) / (1 - am)
        affine[1, i] = q0[i] + h * v0[i] + h * h * (0.5 - beta) * a0[i]
        affine[2, i] = v0[i] + h * (1 - gamma) * a0[i]
    g = np.empty(3)
    _gravity_body(consts, motion[0], g)
    terms = np.empty((3, n, n))
    damping, stiff, A, load = terms[0], terms[1], terms[2], affine[3]
    _step_terms(mats, vecs, consts, motion[1], motion[2], g, f, damping, stiff, load)
    q, v, qdd = out[0], out[1], out[2]
    _states(affine, c, hhb, hg, qdd0, q, v)
    R, delta = np.empty(n), np.empty(n)
    _residual(mats[M_], damping, stiff, load, q, v, qdd0, R)
    if not math.isfinite(_norm(R)):
        return NOT_FINITE
    dq, dv = hhb * c, hg * c
    for i in range(n):
        for j in range(n):
            A[i, j] = mats[M_, i, j] + dv * damping[i, j] + dq * stiff[i, j]
    pivots = np.empty(n, dtype=np.int64)
    if not _lu(A, pivots):
        return SINGULAR
    _lu_solve(A, pivots, R, delta)
    for i in range(n):
        qdd[i] = qdd0[i] - delta[i]
    _states(affine, c, hhb, hg, qdd, q, v)
    for i in range(n):
        out[3, i] = affine[0, i] + c * qdd[i]
    _probes(mats, vecs, consts, g, motion[1], motion[2], f, q, v, qdd, probes)
    return CONVERGED


@njit(void(_A3, _A2, _V, _V, _V, _V, _V, _V, _V), cache=True)
def link_probes(
    mats: FloatArray,
    vecs: FloatArray,
    consts: FloatArray,
    motion: FloatArray,
    f: FloatArray,
    q: FloatArray,
    v: FloatArray,
    qdd: FloatArray,
    probes: FloatArray,
) -> None:
    """The probe values of any state (the initial one) into ``probes``."""
    g = np.empty(3)
    _gravity_body(consts, motion[0], g)
    _probes(mats, vecs, consts, g, motion[1], motion[2], f, q, v, qdd, probes)


class CompiledLink(SwingingLink):
    """SwingingLink whose generalized-α step and probe values are the compiled kernels
    (module docstring); GeneralizedAlpha.step hands a step to ``compiled_step``."""

    def __init__(
        self, body: ReducedBody, motion: JointMotion, gravity: FloatArray, eigenstrain_load: ModalLoad | None = None
    ) -> None:
        super().__init__(body, motion, gravity, eigenstrain_load)
        b, n = self.body, self.n
        self._mats = np.array([self.terms.M, b.K, self._G, self._H, self._K_alpha, self._K_omega2, *self._K_accel])
        self._vecs = np.array([self._load_Z, self._load_ZZ, *b.C]).reshape(5, n)
        self._consts = np.array(
            [*self.gravity, *b.S, b.J[0, 0] + b.J[1, 1], b.mass, float(self._gravity_stiffens)], dtype=float
        )
        self._zero = np.zeros(n)
        self._probed: tuple[FloatArray, FloatArray] | None = None  # (q of the last step's new state, its probe values)

    @classmethod
    def of_tree(cls, bodies: list[TreeBody], gravity: FloatArray) -> SwingingLink | None:
        """As SwingingLink.of_tree, compiled for a modal link; a nodal link (its n × n terms
        sparse, which the kernels' dense arrays are not) takes SwingingLink."""
        if len(bodies) == 1 and bodies[0].body.nodal:
            return SwingingLink.of_tree(bodies, gravity)
        return super().of_tree(bodies, gravity)

    def _motion(self, t: float) -> FloatArray:
        m = self.motion
        return np.array([m.angle(t), m.rate(t), m.acceleration(t)])

    def _load(self, t: float) -> FloatArray:
        """f_T(t) as the kernels' signature has it (contiguous, writeable: another array type
        would compile another specialisation, tens of seconds, in the middle of a run)."""
        if self.eigenstrain_load is None:
            return self._zero
        f = self.eigenstrain_force(t)
        return f if f.flags.c_contiguous and f.flags.writeable and f.dtype == float else np.array(f, dtype=float)

    def compiled_step(self, integrator: GeneralizedAlpha, s: State) -> State:
        """GeneralizedAlpha.step(self, s) in one kernel call; raises as it does (s untouched)."""
        ga, t = integrator, s.t + integrator.dt
        alpha = np.array([ga.dt, ga.alpha_m, ga.alpha_f, ga.beta, ga.gamma])
        out, probes = np.empty((4, self.n)), np.empty(N_PROBES)
        status = link_step(
            self._mats,
            self._vecs,
            self._consts,
            alpha,
            s.q,
            s.v,
            s.qdd,
            s.a,
            self._motion(t),
            self._load(t),
            out,
            probes,
        )
        if status == NOT_FINITE:
            raise FloatingPointError(f"t = {t:g}: the residual is not finite (NaN/inf in the equations)")
        if status == SINGULAR:
            raise np.linalg.LinAlgError(f"step to t = {t:g}: singular Newton matrix")
        ga.iterations = 1
        q, v, qdd, a = out
        self._probed = (q, probes)
        return State(t, q, v, qdd, a)

    def probe_state(self, t: float, q: FloatArray, u: FloatArray, udot: FloatArray) -> ProbeState:
        """As SwingingLink.probe_state, from the kernels: the values the last step computed for
        its new state, or those of this state."""
        if self._probed is not None and self._probed[0] is q:
            probes = self._probed[1]
        else:
            probes = np.empty(N_PROBES)
            link_probes(self._mats, self._vecs, self._consts, self._motion(t), self._load(t), q, u, udot, probes)
        values = cast("list[float]", probes.tolist())  # Python floats: what the probe series stores
        energies = {"kinetic": values[KINETIC], "strain": values[STRAIN], "gravity": values[GRAVITY], "springs": 0.0}
        return [self.motion.angle(t)], [(probes[FORCE : FORCE + 3], values[TORQUE])], energies
