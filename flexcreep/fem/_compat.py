"""Every dolfinx call whose API differs between 0.5 (Debian 12) and 0.9 (Debian 13).

Nothing else in flexcreep checks versions. Features are detected, not version numbers.
"""

from __future__ import annotations

from pathlib import Path

import dolfinx
import dolfinx.fem
import dolfinx.fem.petsc
import dolfinx.geometry
from dolfinx.io import gmshio
from mpi4py import MPI

from flexcreep.fem.collective import on_root

DOLFINX_VERSION = dolfinx.__version__


def read_msh(path: Path, comm: MPI.Comm, gdim: int):
    """Read a ``.msh`` with physical groups into (mesh, cell_tags, facet_tags) on ``comm``.

    ``gmshio.read_from_msh`` is broken in 0.5.2, so rank 0 merges the file into a
    gmsh model and every version goes through ``model_to_mesh``.
    """
    import gmsh

    from flexcreep.fem.mesh import start_gmsh

    def open_msh():
        start_gmsh(gmsh)
        gmsh.option.setNumber("General.Terminal", 0)
        try:
            gmsh.open(str(path))
        except Exception:  # gmsh's parser error: close gmsh, every rank raises it
            gmsh.finalize()
            raise

    on_root(comm, open_msh)
    try:
        result = gmshio.model_to_mesh(gmsh.model, comm, 0, gdim=gdim)
    finally:
        if comm.rank == 0:
            gmsh.finalize()
    if hasattr(result, "mesh"):  # newer dolfinx returns a MeshData record
        return result.mesh, result.cell_tags, result.facet_tags
    return result[0], result[1], result[2]


def vector_space(mesh, degree: int):
    """Continuous Lagrange vector space of the mesh's geometric dimension."""
    gdim = mesh.geometry.dim
    if hasattr(dolfinx.fem, "functionspace"):
        return dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (gdim,)))
    return dolfinx.fem.VectorFunctionSpace(mesh, ("Lagrange", degree))


def scalar_space(mesh, degree: int):
    """Continuous Lagrange scalar space."""
    if hasattr(dolfinx.fem, "functionspace"):
        return dolfinx.fem.functionspace(mesh, ("Lagrange", degree))
    return dolfinx.fem.FunctionSpace(mesh, ("Lagrange", degree))


def space_degree(V) -> int:
    """The polynomial degree of a Lagrange space (a method of the ufl element in 0.5, a
    property of the basix.ufl element later)."""
    degree = V.ufl_element().degree
    return int(degree() if callable(degree) else degree)


def petsc_vec(u):
    """The PETSc vector that backs a dolfinx Function."""
    return u.x.petsc_vec if hasattr(u.x, "petsc_vec") else u.vector


def assemble_matrix(form, bcs, diagonal: float = 1.0):
    """Assembled, finalised PETSc matrix with ``diagonal`` on constrained rows."""
    A = dolfinx.fem.petsc.assemble_matrix(dolfinx.fem.form(form), bcs=bcs, diagonal=diagonal)
    A.assemble()
    return A


def facet_integral_entities(mesh) -> None:
    """Make facet-to-cell connectivity available (needed to locate boundary dofs)."""
    tdim = mesh.topology.dim
    mesh.topology.create_connectivity(tdim - 1, tdim)


def basix_cell(mesh):
    """The basix cell type of the mesh's cells."""
    import basix

    if hasattr(mesh, "basix_cell"):
        return mesh.basix_cell()
    name = dolfinx.cpp.mesh.to_string(mesh.topology.cell_type)
    return basix.cell.string_to_type(name)


def eval_expression(expression, mesh, cells):
    """Values of a dolfinx Expression on the given cells: (cells, points × components)."""
    try:
        return expression.eval(mesh, cells)  # dolfinx >= 0.8
    except TypeError:
        return expression.eval(cells)


def component_dirichlet(V, component: int, dim: int, entities=None, marker=None):
    """u_component = 0 on the given entities of dimension ``dim`` (topological), or at the
    dofs whose coordinates satisfy ``marker`` (geometrical)."""
    from petsc4py import PETSc

    sub = V.sub(component)
    if entities is not None:
        dofs = dolfinx.fem.locate_dofs_topological(sub, dim, entities)
        return dolfinx.fem.dirichletbc(PETSc.ScalarType(0), dofs, sub)
    collapsed = sub.collapse()
    collapsed = collapsed[0] if isinstance(collapsed, tuple) else collapsed
    dofs = dolfinx.fem.locate_dofs_geometrical((sub, collapsed), marker)
    zero = dolfinx.fem.Function(collapsed)
    zero.x.array[:] = 0.0
    return dolfinx.fem.dirichletbc(zero, dofs, sub)


def dofmap_table(V):
    """The dofs (blocks, for a vector space) of each local cell: (cells, dofs per cell)."""
    import numpy as np

    dofmap = V.dofmap.list
    if hasattr(dofmap, "array"):  # AdjacencyList (0.5)
        return dofmap.array.reshape(dofmap.num_nodes, -1)
    return np.asarray(dofmap)


def quadrature_space(mesh, degree: int, shape: tuple[int, ...]):
    """Values at the quadrature points of ``degree`` (default scheme), of a scalar (), vector
    (n,) or matrix (n, n) shape; dofs are cell-major (cell, point, component)."""
    import ufl

    try:
        import basix.ufl

        element = basix.ufl.quadrature_element(mesh.basix_cell().name, value_shape=shape, degree=degree)
        return dolfinx.fem.functionspace(mesh, element)
    except (ImportError, AttributeError):
        cell = mesh.ufl_cell()
        if not shape:
            element = ufl.FiniteElement("Quadrature", cell, degree, quad_scheme="default")
        elif len(shape) == 1:
            element = ufl.VectorElement("Quadrature", cell, degree, dim=shape[0], quad_scheme="default")
        else:
            element = ufl.TensorElement("Quadrature", cell, degree, shape=shape, quad_scheme="default")
        return dolfinx.fem.FunctionSpace(mesh, element)


def lu_solver(comm, prefix: str, symmetric: bool = False):
    """A direct MUMPS KSP with its own options prefix; reuse it, it holds a communicator.
    ``symmetric``: the LDLᵀ (PETSc "cholesky") factorisation of a symmetric, possibly
    indefinite matrix, half the flops and memory of LU (benchmarks/modes3d.py)."""
    from petsc4py import PETSc

    ksp = PETSc.KSP().create(comm)
    ksp.setOptionsPrefix(prefix)
    ksp.setType("preonly")
    ksp.getPC().setType("cholesky" if symmetric else "lu")
    ksp.getPC().setFactorSolverType("mumps")
    ksp.setFromOptions()
    return ksp


def reassemble_matrix(A, compiled_form, bcs, diagonal: float = 1.0):
    """Assemble a compiled bilinear form into an existing matrix (same sparsity)."""
    A.zeroEntries()
    dolfinx.fem.petsc.assemble_matrix(A, compiled_form, bcs=bcs, diagonal=diagonal)
    A.assemble()
    return A


def owned_cells_at(mesh, point):
    """The locally owned cells that contain ``point`` (3 coordinates): none, one, or several
    when it lies on their common boundary."""
    import numpy as np

    tdim = mesh.topology.dim
    points = np.asarray(point, dtype=float).reshape(1, 3)
    if hasattr(dolfinx.geometry, "bb_tree"):
        tree = dolfinx.geometry.bb_tree(mesh, tdim)
        candidates = dolfinx.geometry.compute_collisions_points(tree, points)
    else:
        tree = dolfinx.geometry.BoundingBoxTree(mesh, tdim)
        candidates = dolfinx.geometry.compute_collisions(tree, points)
    cells = np.asarray(dolfinx.geometry.compute_colliding_cells(mesh, candidates, points).links(0))
    return cells[cells < mesh.topology.index_map(tdim).size_local]


def interpolate_expression(u, expr) -> None:
    """u ← the UFL expression interpolated at the interpolation points of u's element."""
    points = u.function_space.element.interpolation_points
    u.interpolate(dolfinx.fem.Expression(expr, points() if callable(points) else points))


def discontinuous_space(mesh, degree: int, components: int):
    """Discontinuous Lagrange functions of ``components`` values (1: scalar) and ``degree``."""
    shape = () if components == 1 else (components,)
    if hasattr(dolfinx.fem, "functionspace"):
        return dolfinx.fem.functionspace(mesh, ("DG", degree, shape))
    if components == 1:
        return dolfinx.fem.FunctionSpace(mesh, ("DG", degree))
    return dolfinx.fem.VectorFunctionSpace(mesh, ("DG", degree), dim=components)


def form_cache_dir() -> Path:
    """The folder of dolfinx's JIT cache of compiled forms (``cache_dir`` of its JIT options:
    ``get_parameters`` in 0.5, ``get_options`` later)."""
    import dolfinx.jit

    options = getattr(dolfinx.jit, "get_options", None) or dolfinx.jit.get_parameters
    return Path(options()["cache_dir"]).expanduser()
