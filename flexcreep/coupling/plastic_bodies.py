"""Elastic–plastic bodies, nodal or modal (coupling.material_bodies): a body whose scene gives
``material.plasticity`` (scene.schema.plasticity) takes its internal force from a
materials.plastic_state.PlasticState at its quadrature points, which takes ε(η), ε_th(t) and
T(t) (for σ_y(T) and E(T)) and gives its energies itself (in plane strain with σ_zz); a modal
one (coordinates = "modal") on its basis, which its plastic-strain correction vectors join
at set-up (:func:`plastic_corrections`, fem.plastic_corrections). A body that also creeps
during the dynamics (von Mises, isotropic hardening) creeps at the same points in the same
local solve (materials.plasticity.creep_plastic_return), over each step's time window.
Outputs besides every material body's: the plastic work so far (probe ``B_plastic_work``; with creep
also ``B_creep_work``), the equivalent plastic strain, the back stress and the equivalent
creep strain as XDMF cell fields, and the summary's permanent set and plastic zone."""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from flexcreep.coupling.material_bodies import MaterialBody
from flexcreep.fem.plastic_corrections import add_plastic_corrections
from flexcreep.materials import tensors
from flexcreep.materials.plastic_state import PlasticState
from flexcreep.multibody.integrators import solve_linear


class PlasticBody(MaterialBody):
    """The plastic state (``state``) of one body (nodal or modal) as its point material
    (``initial_stress``: σ0 at the points, element layout, or None)."""

    yields = True

    def __init__(self, body, eigen, criterion: str, hardening, creep=None, initial_stress=None, corrections: int = 0):
        """``corrections``: the plastic-strain correction vectors of its basis (a modal body's)."""
        material, n_points, layout = body.model.material, eigen.bridge.n_points, body.element_model.name
        self.state = PlasticState(
            material,
            hardening,
            n_points,
            layout,
            criterion,
            creep=creep,
            modulus_table=body.model.E_table,
            initial_stress=initial_stress,
        )
        super().__init__(body, eigen, self.state)
        self.kinematic = hardening.kinematic > 0
        self.coordinates = "modal" if body.nodal is None else "nodal"
        self.corrections = corrections

    @property
    def creeps(self) -> bool:
        return self.state.creep is not None

    @property
    def dissipated(self) -> float:
        """The plastic work dissipated so far [J] (the same on every rank)."""
        return self.force.dissipated - self.force.crept

    def fields(self) -> dict[str, np.ndarray]:
        """Per-point scalar fields of the committed state for the XDMF: ``plastic_strain`` (ε_p),
        ``von_mises`` (of the committed stress) and, with kinematic hardening, ``back_stress``
        (√(3/2 β:β) [Pa])."""
        full = "3d" if self.layout == "3d" else "plane_strain"  # the point state's full layout (σ_zz kept)
        out = {
            "plastic_strain": self.state.p,
            "von_mises": tensors.von_mises(self.state.stress, full),
        }
        if self.kinematic:
            out["back_stress"] = tensors.von_mises(self.state.backstress, full)  # β is deviatoric
        if self.creeps:
            out["creep_strain"] = self.state.c
        return out

    def field_names(self) -> tuple[str, ...]:
        return (
            ("plastic_strain",)
            + (("back_stress",) if self.kinematic else ())
            + (("creep_strain",) if self.creeps else ())
        )

    def summary(self, reduced, eta: np.ndarray, t: float, dim: int) -> dict:
        """Its ``plasticity`` entry: the permanent set (tip deflection after an elastic unloading from the final state
        at time t, its temperature kept: η_r = η − K⁻¹ f(η), exact while the unloading stays
        elastic; a large-deformation body's f(η_r) = 0 by Newton, the force taken off in parts), the plastic zone
        (volume fraction and cells with ε_p > 0, its x range) and the largest ε_p."""
        f, _ = self.force(eta, t)  # a trial at the committed state: f(η) exactly
        self.state.revert()
        # finite deformation unloads along its own path (Newton), small strain in one linear step
        residual = self.force.unloaded(eta, t) if self.bridge.large else eta - solve_linear(reduced.K, f)
        tip = reduced.probes["tip"][:dim]
        p, w, comm = self.state.p, self.bridge.weights, self.comm
        plastic = p > 0
        cells = self.bridge.cell_average(p) > 0
        volume = comm.allreduce(float(w.sum()), op=MPI.SUM)
        x = self.bridge.X[plastic, 0]
        lo = comm.allreduce(float(x.min()) if x.size else np.inf, op=MPI.MIN)
        hi = comm.allreduce(float(x.max()) if x.size else -np.inf, op=MPI.MAX)
        creep = {}
        if self.creeps:
            creep = {
                "creep_work_j": self.crept,
                "c_max": comm.allreduce(float(self.state.c.max(initial=0.0)), op=MPI.MAX),
            }
        return {
            "plasticity": {
                "criterion": self.state.criterion,
                "coordinates": self.coordinates,
                **({"plastic_corrections": self.corrections} if self.coordinates == "modal" else {}),
                "plastic_work_j": self.dissipated,
                **creep,
                "p_max": comm.allreduce(float(p.max(initial=0.0)), op=MPI.MAX),
                "permanent_set_tip_m": (tip @ residual).tolist(),
                "final_tip_m": (tip @ eta).tolist(),
                "plastic_volume_fraction": comm.allreduce(float(w[plastic].sum()), op=MPI.SUM) / volume,
                "plastic_cells": comm.allreduce(int(cells.sum()), op=MPI.SUM),
                "cells": comm.allreduce(int(cells.size), op=MPI.SUM),
                "plastic_x_range_m": [lo, hi] if lo <= hi else None,
            }
        }


def plastic_corrections(bplan, body) -> int:
    """Add a modal plastic body's plastic-strain correction vectors to its basis
    (fem.plastic_corrections, ``bplan.plastic_corrections`` of them, from its virgin point
    state); returns how many joined (0 for an elastic or a nodal body)."""
    if bplan.plasticity is None or not bplan.plastic_corrections:
        return 0
    criterion, hardening = bplan.plasticity
    layout, material = body.element_model.name, bplan.model.material
    return add_plastic_corrections(
        body,
        lambda n: PlasticState(material, hardening, n, layout, criterion),
        bplan.plastic_corrections,
        bplan.temperature,
    )
