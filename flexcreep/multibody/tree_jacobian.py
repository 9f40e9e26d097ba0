"""The exact ∂R/∂q and ∂R/∂u of a modal tree's Kane equations (multibody.tree), by forward
differentiation of the recursion.

Tree.residual's own Jacobian holds the inertia block M = ∂R/∂u̇ exactly but leaves out how
the inertia terms vary with the configuration and the rates (the rotations A_j, partial
velocities Jv_j, Jω_j and bias accelerations of every body, the centrifugal and Coriolis
terms): Newton then contracts only by ~0.03 per iteration on the two-link arm. Here every
kinematic quantity of the recursion carries, besides its value, its derivatives along the
2n directions (q, u) (a trailing axis of length 2n), and the body terms (F, M, Q of
ModalBodyTerms, polynomials in ω, α, a_O − g, η, η̇) are differentiated in closed form:

    dA = (Tφ dφ)~ exp(φ̃) for an elastic slope, dA = A ã dθ for a revolute joint,
    dJv = dJv_p − (dr)~ Jω_p − r̃ dJω_p + dA_p (Φ_P, s), dJω = dJω_p + d(A_p T Ψ_P), ...

The one part not in closed form is the exponential map's bias (d/dt T) φ̇ (tree.elastic_rotation)
differentiated with respect to φ: central differences of that 3-vector (error ~1e-10 of it;
it vanishes in planar scenes). Cost O(bodies × n × (6 + modes)²) per call, no mesh; in
numpy ~4.5 residual evaluations, so the Python step takes it where Newton contracts slowly
(Tree.exact_linearisation), or on every iteration on request (Tree.exact_jacobian).

It applies to trees whose bodies are all modal (``exact_jacobian_applies``); nodal bodies,
bodies reduced with K_σ (geometric stiffness) and bodies with applied loads keep
Tree.residual's Jacobian and the finite-difference fallback.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from flexcreep._typing import FloatArray
from flexcreep.multibody.floating_frame import FrameMotion, ModalBodyTerms
from flexcreep.multibody.reduced_body import NodalCoupling

if TYPE_CHECKING:  # tree.py imports this module
    from flexcreep.multibody.tree import Tree

_BIAS_STEP = 1e-6  # central-difference step of the bias in φ, relative to max(1, |φ|)


def exact_jacobian_applies(tree: Tree) -> bool:
    """Whether ``tree_jacobians`` covers every term of the tree's residual."""
    return not tree.loaded and all(
        not isinstance(terms.body.E, NodalCoupling) and not terms.stiffens for terms in tree.terms
    )


def crossed(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b over the first axis (length 3), the other axes broadcast."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def skews(w: FloatArray) -> FloatArray:
    """w̃ of each column of w (3, m): (3, 3, m)."""
    z = np.zeros_like(w[0])
    out: FloatArray = np.array([[z, -w[2], w[1]], [w[2], z, -w[0]], [-w[1], w[0], z]])
    return out


def _axial(X: FloatArray) -> FloatArray:
    """The axial vector of X − Xᵀ over X's first two axes."""
    return np.array([X[1, 2] - X[2, 1], X[2, 0] - X[0, 2], X[0, 1] - X[1, 0]])


def _matvec(dA: FloatArray, x: FloatArray) -> FloatArray:
    """(dA) x for dA (3, 3, m): (3, m)."""
    product: FloatArray = np.einsum("abm,b->am", dA, x)
    return product


def _tangent_derivative(phi: FloatArray, dphi: FloatArray) -> FloatArray:
    """dT[δ] (3, 3, m) of the exponential map's tangent T(φ) = I + a φ̃ + b φ̃² along the
    columns δ of ``dphi`` (3, m); a, b and a'/x, b'/x as in tree.elastic_rotation."""
    from flexcreep.multibody.tree import elastic_coefficients

    _, a, b, da, db = elastic_coefficients(float(phi @ phi))
    P = skews(phi[:, None])[:, :, 0]
    dP = skews(dphi)
    s = phi @ dphi  # φ·δ per column
    dT: FloatArray = (
        da * s * P[:, :, None]
        + a * dP
        + db * s * (P @ P)[:, :, None]
        + b * (np.einsum("abm,bc->acm", dP, P) + np.einsum("ab,bcm->acm", P, dP))
    )
    return dT


class _Jet:
    """One body's kinematics (inertial) with their derivatives along (q, u): the values of
    tree.Kinematics and, for each, d… with a trailing axis of length 2n."""

    def __init__(self, n: int) -> None:
        m = 2 * n
        self.A: FloatArray = np.eye(3)
        self.dA: FloatArray = np.zeros((3, 3, m))
        self.omega: FloatArray = np.zeros(3)
        self.domega: FloatArray = np.zeros((3, m))
        self.Jw: FloatArray = np.zeros((3, n))
        self.dJw: FloatArray = np.zeros((3, n, m))
        self.beta: FloatArray = np.zeros(3)
        self.dbeta: FloatArray = np.zeros((3, m))
        self.Jv: FloatArray = np.zeros((3, n))
        self.dJv: FloatArray = np.zeros((3, n, m))
        self.bias: FloatArray = np.zeros(3)
        self.dbias: FloatArray = np.zeros((3, m))


def tree_jacobians(
    tree: Tree, t: float, q: FloatArray, u: FloatArray, udot: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """(∂R/∂u, ∂R/∂q) of Tree.residual at (t, q, u, u̇), exact (see the module docstring)."""
    from flexcreep.multibody.tree import FreeSlide, axis_rotation, cross, elastic_rotation

    n = tree.n
    m = 2 * n
    eye = np.eye(m)
    dq, du = eye[:n], eye[n:]  # rows: the tangents of q_i and u_i
    jets: list[_Jet] = []
    dR = np.zeros((n, m))
    for j, b in enumerate(tree.bodies):
        joint = b.joint
        k = _Jet(n)
        # the joint's slide ζ s (parent frame), its rate and their tangents
        zeta, zeta_rate, zeta_accel = tree._slide(j, t, q, u)
        dzeta, dzeta_rate = np.zeros((3, m)), np.zeros((3, m))
        if j in tree.slide_index:
            i = tree.slide_index[j]
            dzeta, dzeta_rate = np.outer(joint.slide_axis, dq[i]), np.outer(joint.slide_axis, du[i])
        if b.parent < 0:
            if j in tree.slide_index:
                k.Jv[:, tree.slide_index[j]] += joint.slide_axis
            k.bias = zeta_accel.copy()
        else:
            p = jets[b.parent]
            idx = tree._modal_slice[b.parent]
            Phi, Psi = tree.attach_maps[j]
            eta_p, deta_p = q[idx], u[idx]
            rho = b.attach + Phi @ eta_p + zeta
            drho = Phi @ dq[idx] + dzeta
            r, dr = p.A @ rho, _matvec(p.dA, rho) + p.A @ drho
            rho_rate = Phi @ deta_p + zeta_rate
            r_rate = p.A @ rho_rate
            dr_rate = _matvec(p.dA, rho_rate) + p.A @ (Phi @ du[idx] + dzeta_rate)
            k.Jv = p.Jv - crossed(r[:, None], p.Jw)
            k.dJv = p.dJv - crossed(dr[:, None, :], p.Jw[:, :, None]) - crossed(r[:, None, None], p.dJw)
            k.Jv[:, idx] += p.A @ Phi
            k.dJv[:, idx] += np.einsum("abm,bk->akm", p.dA, Phi)
            if j in tree.slide_index:
                i = tree.slide_index[j]
                k.Jv[:, i] += p.A @ joint.slide_axis
                k.dJv[:, i] += _matvec(p.dA, joint.slide_axis)
            w_r = cross(p.omega, r)
            dw_r = crossed(p.domega, r[:, None]) + crossed(p.omega[:, None], dr)
            k.bias = p.bias + cross(p.beta, r) + cross(p.omega, w_r) + 2.0 * cross(p.omega, r_rate)
            k.bias = k.bias + p.A @ zeta_accel
            k.dbias = (
                p.dbias
                + crossed(p.dbeta, r[:, None])
                + crossed(p.beta[:, None], dr)
                + crossed(p.domega, w_r[:, None])
                + crossed(p.omega[:, None], dw_r)
                + 2.0 * (crossed(p.domega, r_rate[:, None]) + crossed(p.omega[:, None], dr_rate))
                + _matvec(p.dA, zeta_accel)
            )
            # the elastic slope exp(φ̃), φ = Ψ η_p: dA = (T dφ)~ exp(φ̃), dT = dT[dφ]
            phi, dphi = Psi @ eta_p, Psi @ deta_p
            R_el, T_el, bias_el = elastic_rotation(phi, dphi)
            d_phi, d_dphi = Psi @ dq[idx], Psi @ du[idx]
            dR_el = crossed((T_el @ d_phi)[:, None, :], R_el[:, :, None])
            dT_el = _tangent_derivative(phi, d_phi)
            # the bias (d/dt T) φ̇ = dT[φ̇] φ̇: exact in φ̇, central differences in φ
            dbias_el = _matvec(_tangent_derivative(phi, d_dphi), dphi) + (
                _tangent_derivative(phi, dphi[:, None])[:, :, 0] @ d_dphi
            )
            h = _BIAS_STEP * max(1.0, float(np.abs(phi).max()))
            bias_phi = np.empty((3, 3))
            for c in range(3):
                e = np.zeros(3)
                e[c] = h
                bias_phi[:, c] = (elastic_rotation(phi + e, dphi)[2] - elastic_rotation(phi - e, dphi)[2]) / (2 * h)
            dbias_el = dbias_el + bias_phi @ d_phi
            Tphi = T_el @ dphi
            w_el = p.A @ Tphi
            dw_el = _matvec(p.dA, Tphi) + p.A @ (_matvec(dT_el, dphi) + T_el @ d_dphi)
            TPsi = T_el @ Psi
            k.Jw = p.Jw.copy()
            k.dJw = p.dJw.copy()
            k.Jw[:, idx] += p.A @ TPsi
            k.dJw[:, idx] += np.einsum("abm,bk->akm", p.dA, TPsi) + np.einsum("ab,bcm,ck->akm", p.A, dT_el, Psi)
            k.beta = p.beta + cross(p.omega, w_el) + p.A @ bias_el
            k.dbeta = (
                p.dbeta
                + crossed(p.domega, w_el[:, None])
                + crossed(p.omega[:, None], dw_el)
                + _matvec(p.dA, bias_el)
                + p.A @ dbias_el
            )
            k.omega, k.domega = p.omega + w_el, p.domega + dw_el
            k.A = p.A @ R_el
            k.dA = np.einsum("abm,bc->acm", p.dA, R_el) + np.einsum("ab,bcm->acm", p.A, dR_el)
        # the revolute joint: A = A_joint R(a, θ), ω = ω_joint + θ̇ A_joint a
        if joint.free:
            i = tree.joint_index[j]
            theta, rate, accel = q[i], u[i], 0.0
            dtheta, drate = dq[i], du[i]
        else:
            motion = joint.prescribed
            assert motion is not None  # not free
            theta, rate, accel = motion.angle(t), motion.rate(t), motion.acceleration(t)
            dtheta = drate = np.zeros(m)
        axis = k.A @ joint.axis
        daxis = _matvec(k.dA, joint.axis)
        if joint.free:
            k.Jw[:, tree.joint_index[j]] += axis
            k.dJw[:, tree.joint_index[j]] += daxis
        k.dbeta = (
            k.dbeta
            + np.outer(cross(k.omega, axis), drate)
            + rate * (crossed(k.domega, axis[:, None]) + crossed(k.omega[:, None], daxis))
            + accel * daxis
        )
        k.beta = k.beta + rate * cross(k.omega, axis) + accel * axis
        k.domega = k.domega + np.outer(axis, drate) + rate * daxis
        k.omega = k.omega + rate * axis
        Rj = axis_rotation(joint.axis, theta, tree._axis_squares[j])
        RK = Rj @ tree._axis_squares[j][0]  # dR(a, θ)/dθ = R ã
        k.dA = np.einsum("abm,bc->acm", k.dA, Rj) + np.einsum("ab,m->abm", k.A @ RK, dtheta)
        k.A = k.A @ Rj
        jets.append(k)
        _body_terms(tree.terms[j], k, tree.gravity, t, q, u, udot, tree._modal_slice[j], dq, du, dR)
    for j, i in tree.joint_index.items():
        dR[i, i] += tree.bodies[j].joint.stiffness
        dR[i, n + i] += tree.bodies[j].joint.damping
    for j, i in tree.slide_index.items():
        slide = tree.bodies[j].joint.slide
        assert isinstance(slide, FreeSlide)  # the slides with an index
        dR[i, i] += slide.stiffness
        dR[i, n + i] += slide.damping
    for j, C in tree.damping.items():
        modal = tree.modal_index[j]
        dR[np.ix_(modal, n + modal)] += C
    return dR[:, n:], dR[:, :n]


def _body_terms(
    terms: ModalBodyTerms,
    k: _Jet,
    gravity: FloatArray,
    t: float,
    q: FloatArray,
    u: FloatArray,
    udot: FloatArray,
    idx: slice,
    dq: FloatArray,
    du: FloatArray,
    dR: FloatArray,
) -> None:
    """Add to dR the derivatives of body ``terms``' part of the residual: T6ᵀ (F, M) and its
    modal equations Q (ModalBodyTerms.joint_loads, elastic_equation), k its kinematics."""
    body = terms.body
    nb = terms.n
    eta, deta, ddeta = q[idx], u[idx], udot[idx]
    d_eta, d_deta = dq[idx], du[idx]
    At, dAt = k.A.T, k.dA.transpose(1, 0, 2)
    alpha_i, dalpha_i = k.Jw @ udot + k.beta, np.einsum("akm,k->am", k.dJw, udot) + k.dbeta
    accel_i, daccel_i = k.Jv @ udot + k.bias, np.einsum("akm,k->am", k.dJv, udot) + k.dbias
    omega, domega = At @ k.omega, _matvec(dAt, k.omega) + At @ k.domega
    alpha, dalpha = At @ alpha_i, _matvec(dAt, alpha_i) + At @ dalpha_i
    rel = At @ (accel_i - gravity)
    drel = _matvec(dAt, accel_i - gravity) + At @ daccel_i
    W, dW = skews(omega[:, None])[:, :, 0], skews(domega)
    Omega2 = skews(alpha[:, None])[:, :, 0] + W @ W
    dOmega2 = skews(dalpha) + np.einsum("abm,bc->acm", dW, W) + np.einsum("ab,bcm->acm", W, dW)
    # the deformed moments ∫w dm, ∫w_a Φ_bk dm, ∫w⊗w dm and their η-derivatives
    first, Wd, Jw = terms.deformed_moments(eta)
    E = body.E  # E[a, b, k, l] = ∫Φ_ak Φ_bl dm
    assert not isinstance(E, NodalCoupling)  # exact_jacobian_applies
    dfirst = body.C @ d_eta
    dWd = np.einsum("ablk,lm->abkm", E, d_eta)
    D_d = np.einsum("abk,km->abm", body.D, d_eta)
    dJw = D_d + D_d.transpose(1, 0, 2) + np.einsum("abk,km->abm", (E + E.transpose(0, 1, 3, 2)) @ eta, d_eta)
    # F = C η̈ + 2 ω̃ C η̇ + Ω2 ∫w + m (a_O − g)
    C_deta = body.C @ deta
    dF = (
        2.0 * (_matvec(dW, C_deta) + W @ (body.C @ d_deta))
        + _matvec(dOmega2, first)
        + Omega2 @ dfirst
        + body.mass * drel
    )
    # Q_ab = ∫ w_a (a − g)_b dm: Wd η̈ + 2 (Wd η̇) ω̃ᵀ + Jw Ω2ᵀ + ∫w ⊗ rel
    Wd_deta = Wd @ deta
    dWd_deta = np.einsum("abkm,k->abm", dWd, deta) + np.einsum("abk,km->abm", Wd, d_deta)
    dQm = (
        np.einsum("abkm,k->abm", dWd, ddeta)
        + 2.0 * (np.einsum("acm,bc->abm", dWd_deta, W) + np.einsum("ac,bcm->abm", Wd_deta, dW))
        + np.einsum("acm,bc->abm", dJw, Omega2)
        + np.einsum("ac,bcm->abm", Jw, dOmega2)
        + np.einsum("am,b->abm", dfirst, rel)
        + np.einsum("a,bm->abm", first, drel)
    )
    dFM = np.concatenate([dF, _axial(dQm)])
    # the body's joint loads F, M (body frame) and its T6 = (Aᵀ Jv, Aᵀ Jω) on u̇
    loads = terms.joint_loads(
        FrameMotion(k.A, omega, alpha, At @ accel_i), At @ gravity, eta, deta, ddeta, (first, Wd, Jw)
    )
    FM = np.concatenate([loads.force, loads.moment])
    T6 = np.concatenate([At @ k.Jv, At @ k.Jw])
    dT6 = np.concatenate(
        [
            np.einsum("abm,bk->akm", dAt, k.Jv) + np.einsum("ab,bkm->akm", At, k.dJv),
            np.einsum("abm,bk->akm", dAt, k.Jw) + np.einsum("ab,bkm->akm", At, k.dJw),
        ]
    )
    dR += np.einsum("ckm,c->km", dT6, FM) + T6.T @ dFM
    if nb == 0:
        return
    # Q = M η̈ + 2 G(ω̃) η̇ + (K + G(Ω2)) η + Ω2 : D + Cᵀ (a_O − g), G(X) = Σ_ab X_ab E[a,b]
    stiffness = terms.K if terms.internal is None else terms.internal(eta, t)[1]
    dQ = (
        2.0 * np.einsum("abm,abk->km", dW, E @ deta)
        + 2.0 * terms.contract(W) @ d_deta
        + np.einsum("abm,abk->km", dOmega2, E @ eta)
        + (stiffness + terms.contract(Omega2)) @ d_eta
        + np.einsum("abm,bak->km", dOmega2, body.D)
        + body.C.T @ drel
    )
    dR[idx] += dQ
