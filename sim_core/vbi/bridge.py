"""The bridge subsystem: Newmark steps on the full FE DOFs or on a modal basis.

Equation of motion (Yau et al. eq. 12, bridge part): ``M u'' + C u' + r(u) = p_w + f_c``
with the restoring force advanced incrementally, ``r_{n+1} = r_n + K_t (u_{n+1} - u_n)``,
so that the tangent stiffness ``K_t`` may follow the cable tensions (Ernst's modulus,
eq. 11) between steps without upsetting equilibrium. Newmark's average acceleration
(beta = 1/4, gamma = 1/2) gives for the increment

    (K_t + 2/dt C + 4/dt^2 M) du = p_{n+1} - r_n + M (4/dt u'_n + u''_n) + C u'_n,

whose matrix is factored once per stiffness (``scipy.sparse.linalg.splu`` for the full
model, a dense inverse for the modal one). In the modal basis ``u = Phi eta`` with the
first ``n_modes`` mass-normalised modes; M, C and K_t are projected (``Phi^T X Phi``), so
a stiffness update stays consistent in the same basis.

Deck operators (:class:`ContactTable`, :class:`DeckLoadOperator`) are built only through
the model's ``deck_point_operator(x, y)``, which moves a point rigidly with the deck axis
(torsion through the lateral offset), so any model with that contract can be used.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from sim_core.kernels import linalg as linalg_kernels
from sim_core.kernels import step as step_kernels
from sim_core.vbi.config import SolverConfig

#: The unused form of a dense-or-sparse kernel argument.
_NO_DENSE = np.zeros((0, 0))
_NO_INDEX = np.zeros((1, 1), dtype=np.intp)
_NO_INT = np.zeros(1, dtype=np.intp)
_NO_FLOAT = np.zeros(1)


def kernel_operator(matrix: Any, dense: bool) -> tuple[Any, Any, Any, Any]:
    """A matrix as the kernels take it (:mod:`sim_core.kernels.linalg`): (dense row-major,
    CSR indptr, indices, data), the unused form empty."""
    if dense:
        return np.ascontiguousarray(matrix, dtype=np.float64), _NO_INT, _NO_INT, _NO_FLOAT
    csr = sp.csr_matrix(matrix)
    csr.sort_indices()
    return (
        _NO_DENSE,
        csr.indptr.astype(np.intp),
        csr.indices.astype(np.intp),
        np.ascontiguousarray(csr.data, dtype=np.float64),
    )


class DeckModel(Protocol):
    """What the solver needs of a bridge model (``sim_core.fe.StructuralModel`` has it)."""

    n_dof: int
    mass: sp.csr_matrix
    stiffness: sp.csr_matrix
    damping: sp.csr_matrix
    deck_length_m: float

    def deck_point_operator(self, x_m: float, y_m: float) -> sp.csr_matrix: ...

    def deck_nodes(self) -> Any: ...

    def modes(self, count: int) -> Any: ...

    def cable_tensions_n(self, u: NDArray[np.float64]) -> NDArray[np.float64]: ...

    def with_cable_tensions(self, tensions_n: NDArray[np.float64]) -> DeckModel: ...


def _stacked_operators(model: DeckModel, x_m: NDArray[np.float64], y_m: float) -> sp.csr_matrix:
    """(3 S, n_dof): the deck point operators at stations x_m (S,) and offset y_m, stacked;
    in one call when the model offers ``deck_point_operators`` (StructuralModel does)."""
    many = getattr(model, "deck_point_operators", None)
    if many is not None:
        return sp.csr_matrix(many(x_m, y_m))
    return sp.csr_matrix(sp.vstack([model.deck_point_operator(float(x), y_m) for x in x_m]))


class ContactTable:
    """Deck point operator tabulated along the deck, interpolated linearly in x.

    ``H(x, y) = H0(x) + y D(x)`` exactly (rigid offset), and H0, D are tabulated at
    stations ``step`` apart and blended linearly; the error is the interpolation error of
    the deck's shape functions over ``step`` (O(step^2) relative to curvature). Off the
    deck (x < 0 or x > L) the operator is zero: the road there is rigid.

    For a full model the rows are kept sparse as padded (index, value) pairs; for a modal
    basis they are dense in the modal coordinates.
    """

    def __init__(self, model: DeckModel, basis: NDArray[np.float64] | None, step_m: float) -> None:
        length = float(model.deck_length_m)
        count = max(int(np.ceil(length / step_m)), 1) + 1
        self.length_m = length
        self.stations_m = np.linspace(0.0, length, count)
        self.step_m = length / (count - 1)
        self.n = basis.shape[1] if basis is not None else int(model.n_dof)
        self.dense = basis is not None
        h0_all = _stacked_operators(model, self.stations_m, 0.0)
        dh_all = sp.csr_matrix(_stacked_operators(model, self.stations_m, 1.0) - h0_all)
        self._tables: dict[tuple[int, float], int] = {}  # (component, offset) -> table row
        self._table_stack = np.zeros((0, count, self.n))
        if basis is not None:
            self.index = np.broadcast_to(np.arange(self.n), (count, self.n))
            self.h0 = np.asarray(h0_all @ basis).reshape(count, 3, self.n)  # (n_st, 3, n)
            self.dh = np.asarray(dh_all @ basis).reshape(count, 3, self.n)
            return
        # Full model: keep, per station, only the columns the operator touches.
        sparse_rows = []
        for station in range(count):
            h0 = h0_all[3 * station : 3 * station + 3]
            dh = dh_all[3 * station : 3 * station + 3]
            cols = np.union1d(h0.indices, dh.indices)
            sparse_rows.append((cols, h0[:, cols].toarray(), dh[:, cols].toarray()))
        width = max(max(r[0].size for r in sparse_rows), 1)
        self.index = np.zeros((count, width), dtype=np.intp)
        self.h0 = np.zeros((count, 3, width))
        self.dh = np.zeros((count, 3, width))
        for station, (cols, h0_cols, dh_cols) in enumerate(sparse_rows):
            self.index[station, : cols.size] = cols
            self.h0[station, :, : cols.size] = h0_cols
            self.dh[station, :, : cols.size] = dh_cols

    def _offset_tables(
        self, component: NDArray[np.intp], y_m: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Tables ``H0[:, c] + y D[:, c]`` (n_pairs, n_st, n) for the distinct (component,
        offset) pairs among the points (cached), and each point's pair."""
        which = np.empty(component.size, dtype=np.intp)
        for i, (c, y) in enumerate(zip(component.tolist(), y_m.tolist(), strict=True)):
            key = (int(c), float(y))
            if key not in self._tables:
                self._tables[key] = len(self._table_stack)
                table = self.h0[:, key[0]] + key[1] * self.dh[:, key[0]]
                self._table_stack = np.concatenate([self._table_stack, table[None]])
            which[i] = self._tables[key]
        return self._table_stack, which

    def offset_rows(
        self, shape: tuple[int, ...], y_m: NDArray[np.float64], component: NDArray[np.intp]
    ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """The flattened offset tables (n_pairs n_st, n) and each point's table (points
        flat, of ``shape``); H0 + y D per distinct (component, offset) is tabulated once,
        the same numbers as forming them point by point. The pairs are found on the
        offsets' and components' own (unbroadcast) shape."""
        y_arr = np.asarray(y_m, dtype=np.float64)
        comp_arr = np.asarray(component, dtype=np.intp)
        if y_arr.shape == comp_arr.shape == shape:  # nothing to broadcast
            table, which = self._offset_tables(comp_arr.ravel(), y_arr.ravel())
            return table.reshape(-1, self.n), which
        y_own, comp_own = np.broadcast_arrays(y_arr, comp_arr)
        table, which_own = self._offset_tables(comp_own.ravel(), y_own.ravel())
        which = np.broadcast_to(which_own.reshape(y_own.shape), shape).ravel()
        return table.reshape(-1, self.n), np.ascontiguousarray(which, dtype=np.intp)

    def rows(
        self, x_m: NDArray[np.float64], y_m: NDArray[np.float64], component: NDArray[np.intp]
    ) -> ContactRows:
        """Operator rows for contact points (P,): stations, offsets, map component 0-2."""
        index, value, on = self.row_arrays(x_m, y_m, component)
        return ContactRows(index, value, on, self.n, dense=self.dense)

    def probe(self, y_m: NDArray[np.float64], component: NDArray[np.intp]) -> ContactProbe:
        """Points (P,) at fixed lateral offsets and components, read at any stations
        (:class:`ContactProbe`)."""
        return ContactProbe(self, y_m, component)

    def row_arrays(
        self, x_m: NDArray[np.float64], y_m: NDArray[np.float64], component: NDArray[np.intp]
    ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_]]:
        """``index`` (..., k), ``value`` (..., k) and ``on_deck`` (...) of contact points of
        any shape (...): the arrays of :meth:`rows`, elementwise in the points, so that a
        block of time steps can be tabulated at once with the same values as step by step."""
        x = np.ascontiguousarray(x_m, dtype=np.float64)
        shape = x.shape
        x = x.ravel()
        if self.dense:
            table, which = self.offset_rows(shape, y_m, component)
            count = self.stations_m.size
            on = np.empty(x.size, dtype=np.bool_)
            row = np.empty(x.size, dtype=np.intp)
            s = np.empty(x.size)
            step_kernels.row_weights(x, self.length_m, self.step_m, count, which, on, row, s)
            value = np.empty((x.size, self.n))
            step_kernels.interpolate_rows(table, row, s, on, np.ones(x.size), value)
            index = np.broadcast_to(self.index[0], value.shape)
            return index.reshape(*shape, self.n), value.reshape(*shape, self.n), on.reshape(shape)
        y = np.broadcast_to(np.asarray(y_m, dtype=np.float64), shape).ravel()
        comp = np.broadcast_to(np.asarray(component, dtype=np.intp), shape).ravel()
        on = (x >= 0.0) & (x <= self.length_m)
        position = np.clip(x, 0.0, self.length_m) / self.step_m
        j = np.minimum(position.astype(np.intp), self.stations_m.size - 2)
        s = (position - j)[:, None]
        weight_on = on[:, None].astype(np.float64)
        v0 = (self.h0[j, comp] + y[:, None] * self.dh[j, comp]) * (1.0 - s) * weight_on
        v1 = (self.h0[j + 1, comp] + y[:, None] * self.dh[j + 1, comp]) * s * weight_on
        index = np.hstack([self.index[j], self.index[j + 1]])
        value = np.hstack([v0, v1])
        k = value.shape[1]
        return index.reshape(*shape, k), value.reshape(*shape, k), on.reshape(shape)


@dataclass(frozen=True)
class ContactRows:
    """Rows of the contact operator for P points: ``index``/``value`` (P, k), ``on_deck``
    (P,) and the number of unknowns ``n``. ``gather(u)`` is G u, ``scatter(f)`` is G^T f.
    With ``dense`` (a modal basis: k = n and ``index`` is 0..n-1 in every row) both are
    plain matrix products."""

    index: NDArray[np.intp]
    value: NDArray[np.float64]
    on_deck: NDArray[np.bool_]
    n: int
    dense: bool = False

    def gather(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Displacements (P,) of the contact points along their components."""
        return step_kernels.gather_rows(  # type: ignore[no-any-return]
            self.dense,
            self._kernel_index,
            np.ascontiguousarray(self.value, dtype=np.float64),
            np.ascontiguousarray(self.on_deck, dtype=np.bool_),
            np.ascontiguousarray(u, dtype=np.float64),
        )

    def scatter(self, force: NDArray[np.float64]) -> NDArray[np.float64]:
        """Generalized load (n,) of point forces (P,) along the points' components."""
        return step_kernels.scatter_rows(  # type: ignore[no-any-return]
            self.dense,
            self._kernel_index,
            np.ascontiguousarray(self.value, dtype=np.float64),
            np.ascontiguousarray(self.on_deck, dtype=np.bool_),
            np.ascontiguousarray(force, dtype=np.float64),
            self.n,
        )

    @property
    def _kernel_index(self) -> NDArray[np.intp]:
        return _NO_INDEX if self.dense else np.ascontiguousarray(self.index, dtype=np.intp)


class ContactProbe:
    """Deck displacements at points (P,) of fixed lateral offsets and map components, at
    stations that change: ``table.rows(x, y, component).gather(u)``, by the same kernels,
    with the offset tables and buffers set up once (the ground truth under the test car,
    read at every IMU sample)."""

    def __init__(
        self, table: ContactTable, y_m: NDArray[np.float64], component: NDArray[np.intp]
    ) -> None:
        self._table = table
        self._y = np.ascontiguousarray(y_m, dtype=np.float64).ravel()
        self._component = np.ascontiguousarray(component, dtype=np.intp).ravel()
        count = self._y.size
        if table.dense:
            self._offsets, self._which = table.offset_rows((count,), self._y, self._component)
            self._value = np.empty((count, table.n))
            self._sign = np.ones(count)

    def displacements(
        self, x_m: NDArray[np.float64], u: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Displacements (P,) of the points at stations ``x_m`` (P,) for the state u."""
        return self.displacements_many(np.reshape(x_m, (1, -1)), np.reshape(u, (1, -1)))[0]

    def displacements_many(
        self, x_m: NDArray[np.float64], u: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Displacements (K, P) of the points at stations ``x_m`` (K, P), row k for the
        state ``u[k]`` (K, n): row by row the numbers of :meth:`displacements`."""
        table = self._table
        x = np.ascontiguousarray(x_m, dtype=np.float64)
        states = np.ascontiguousarray(u, dtype=np.float64)
        if not table.dense:
            return np.array(
                [
                    table.rows(xk, self._y, self._component).gather(uk)
                    for xk, uk in zip(x, states, strict=True)
                ]
            ).reshape(x.shape)
        count = x.size
        on = np.empty(count, dtype=np.bool_)
        row = np.empty(count, dtype=np.intp)
        weight = np.empty(count)
        step_kernels.row_weights(
            x.ravel(),
            table.length_m,
            table.step_m,
            table.stations_m.size,
            np.tile(self._which, x.shape[0]),
            on,
            row,
            weight,
        )
        return step_kernels.probe_displacements(  # type: ignore[no-any-return]
            self._offsets,
            row.reshape(x.shape),
            weight.reshape(x.shape),
            on.reshape(x.shape),
            self._sign,
            states,
            self._value,
        )


class DeckLoadOperator:
    """Nodal loads and nodal kinematics of the deck axis through the point operator.

    For deck stations x_i (the model's deck nodes), builds W (6 n_nodes, n) so that
    ``W u`` is (ux, uy, uz, rx, ry, rz) at each node and ``W^T F`` is the generalized load
    of nodal forces and moments F (n_nodes, 6) by virtual work: translations from
    ``H(x, 0)``; ``rx = d uz / dy`` and ``rz = -d ux / dy`` from the rigid offset;
    ``ry = -d uz / dx`` by a central difference of 1 mm (one-sided at the ends).
    """

    def __init__(self, model: DeckModel, basis: NDArray[np.float64] | None) -> None:
        nodes = model.deck_nodes()
        self.x_m = np.asarray(nodes.x_m, dtype=np.float64)
        self.length_m = np.asarray(nodes.length_m, dtype=np.float64)
        length = float(model.deck_length_m)
        delta = 1.0e-3
        count = self.x_m.size
        h0 = _stacked_operators(model, self.x_m, 0.0)
        d = _stacked_operators(model, self.x_m, 1.0) - h0
        ahead = np.minimum(self.x_m + delta, length)
        behind = np.maximum(self.x_m - delta, 0.0)
        slope = sp.diags(np.repeat(1.0 / (ahead - behind), 3)) @ (
            _stacked_operators(model, ahead, 0.0) - _stacked_operators(model, behind, 0.0)
        )
        # Per node: rows ux uy uz (from H0), rx = d(uz)/dy, ry = -d(uz)/dx, rz = -d(ux)/dy;
        # stacked block by block, then interleaved node by node.
        node = np.arange(count)
        stacked = sp.vstack([h0, d[3 * node + 2], -slope[3 * node + 2], -d[3 * node]]).tocsr()
        order = np.column_stack(
            [
                3 * node,
                3 * node + 1,
                3 * node + 2,
                3 * count + node,
                4 * count + node,
                5 * count + node,
            ]
        ).ravel()
        matrix = stacked[order].tocsr()  # (6 n_nodes, n_dof), rows ux uy uz rx ry rz
        if basis is not None:
            self._w: Any = np.asarray(matrix @ basis)
        else:
            self._w = matrix
        self._operator = (basis is not None, *kernel_operator(self._w, basis is not None))
        self._n = int(matrix.shape[1]) if basis is None else int(basis.shape[1])
        # The rows uy, uz, rx of each node, which the buffeting loads read and load.
        wind_rows = (6 * node[:, None] + np.array([1, 2, 3])).ravel()
        self.wind_operator = (
            basis is not None,
            *kernel_operator(self._w[wind_rows], basis is not None),
        )

    @property
    def n_nodes(self) -> int:
        """Number of deck nodes."""
        return int(self.x_m.size)

    def kinematics(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Nodal (ux, uy, uz, rx, ry, rz) (n_nodes, 6) of unknowns u (n,)."""
        x = np.ascontiguousarray(u, dtype=np.float64)
        return linalg_kernels.product(self._operator, x).reshape(-1, 6)  # type: ignore[no-any-return]

    def load(self, forces: NDArray[np.float64]) -> NDArray[np.float64]:
        """Generalized load (n,) of nodal forces and moments (n_nodes, 6), map axes."""
        f = np.ascontiguousarray(forces, dtype=np.float64).reshape(-1)
        return linalg_kernels.transpose_product(self._operator, f, self._n)  # type: ignore[no-any-return]


@dataclass
class BridgeState:
    """Unknowns u, u', u'' (n,) and the restoring force r (n,) of the bridge subsystem."""

    u: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]
    restoring: NDArray[np.float64]


class BridgeSubsystem:
    """The bridge's Newmark integrator on full or modal unknowns (see the module docs).

    Args:
        model: the structural model (contract of ``sim_core.fe.StructuralModel``).
        config: time step, basis and modal count.

    Attributes:
        n: number of unknowns (FE DOFs or modes).
        modal_frequencies_hz, modal_kinds: the modes of the basis (empty for the full model).
        modes: the model's modal solution behind the basis (None for the full model).
    """

    def __init__(self, model: DeckModel, config: SolverConfig) -> None:
        self.model = model
        self.dt_s = config.dt_s
        self.modal = config.basis == "modal"
        if self.modal:
            count = min(config.n_modes, int(model.n_dof))
            modes = model.modes(count)
            self.modes: Any | None = modes
            self.basis: NDArray[np.float64] | None = np.asarray(modes.shapes, dtype=np.float64)
            self.modal_frequencies_hz = np.asarray(modes.frequencies_hz, dtype=np.float64)
            self.modal_kinds: tuple[str, ...] = tuple(modes.kinds)
            phi = self.basis
            self._mass: Any = phi.T @ (model.mass @ phi)
            self._damping: Any = phi.T @ (model.damping @ phi)
            self._stiffness: Any = phi.T @ (model.stiffness @ phi)
            self.n = phi.shape[1]
        else:
            self.modes = None
            self.basis = None
            self.modal_frequencies_hz = np.zeros(0)
            self.modal_kinds = ()
            self._mass = model.mass.tocsc()
            self._damping = model.damping.tocsc()
            self._stiffness = model.stiffness.tocsc()
            self.n = int(model.n_dof)
        zeros = np.zeros(self.n)
        self.state = BridgeState(zeros.copy(), zeros.copy(), zeros.copy(), zeros.copy())
        self._factor()
        # u plus the increment of the step's fixed load alone (set by begin_step).
        self._start: NDArray[np.float64] = np.zeros(self.n)

    def _factor(self) -> None:
        dt = self.dt_s
        effective = self._stiffness + (2.0 / dt) * self._damping + (4.0 / dt**2) * self._mass
        if self.modal:
            inverse = np.ascontiguousarray(np.linalg.inv(effective))
            self.kernel_factor: tuple[Any, ...] = (inverse, _NO_INT, _NO_FLOAT)
            matrices = np.ascontiguousarray(np.stack([self._mass, self._damping, self._stiffness]))
            self.kernel_operators: tuple[Any, ...] = (
                True,
                matrices,
                _NO_INT,
                _NO_INT,
                np.zeros((3, 1)),
            )
            return
        lu = spla.splu(sp.csc_matrix(effective))
        ints, values = [], []
        for triangle in (sp.csc_matrix(lu.L), sp.csc_matrix(lu.U)):
            ints += [triangle.indptr, triangle.indices]
            values.append(triangle.data)
        ints += [lu.perm_r, lu.perm_c]
        self.kernel_factor = (
            _NO_DENSE,
            np.concatenate(ints).astype(np.intp),
            np.ascontiguousarray(np.concatenate(values), dtype=np.float64),
        )
        # M, C and K_t on their common sparsity pattern (each with its own zeros there).
        pattern = sp.csr_matrix(abs(self._mass) + abs(self._damping) + abs(self._stiffness))
        pattern.sort_indices()
        rows = np.repeat(np.arange(self.n), np.diff(pattern.indptr))
        data = np.stack(
            [
                np.asarray(sp.csr_matrix(m)[rows, pattern.indices]).ravel()
                for m in (self._mass, self._damping, self._stiffness)
            ]
        )
        self.kernel_operators = (
            False,
            np.zeros((3, 0, 0)),
            pattern.indptr.astype(np.intp),
            pattern.indices.astype(np.intp),
            np.ascontiguousarray(data, dtype=np.float64),
        )

    @property
    def kernel_state(self) -> tuple[NDArray[np.float64], ...]:
        """(u, u', u'', r), the arrays the kernels update in place."""
        s = self.state
        return (s.u, s.v, s.a, s.restoring)

    def full_displacement(self, u: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """FE displacement vector (model.n_dof,) of subsystem unknowns (default: current)."""
        x = self.state.u if u is None else u
        return self.basis @ x if self.basis is not None else x

    def update_stiffness(self, model: DeckModel) -> None:
        """Use ``model.stiffness`` as the tangent from now on and refactor."""
        self.model = model
        if self.basis is not None:
            self._stiffness = self.basis.T @ (model.stiffness @ self.basis)
        else:
            self._stiffness = model.stiffness.tocsc()
        self._factor()

    def set_static(self, load: NDArray[np.float64]) -> None:
        """Static state ``K u = load`` at rest (r = K u, a = 0)."""
        if self.modal:
            u = np.linalg.solve(self._stiffness, load)
        else:
            u = spla.splu(sp.csc_matrix(self._stiffness)).solve(load)
        self.state = BridgeState(u, np.zeros(self.n), np.zeros(self.n), self._stiffness @ u)

    def set_rest(self, load: NDArray[np.float64]) -> None:
        """At rest, undeformed, with the initial acceleration ``M a = load``."""
        if self.modal:
            a = np.linalg.solve(self._mass, load)
        else:
            a = spla.splu(sp.csc_matrix(self._mass)).solve(load)
        zeros = np.zeros(self.n)
        self.state = BridgeState(zeros.copy(), zeros.copy(), a, zeros.copy())

    def begin_step(self, load: NDArray[np.float64]) -> None:
        """Fix the non-contact load (n,) of the step and the increment it causes alone."""
        step_kernels.bridge_begin_step(
            self.dt_s,
            self.kernel_operators,
            self.kernel_factor,
            self.kernel_state,
            np.ascontiguousarray(load, dtype=np.float64),
            self._start,
        )

    def trial(self, contact_load: NDArray[np.float64]) -> NDArray[np.float64]:
        """End-of-step u for the step's fixed load plus a contact load (n,)."""
        if not np.any(contact_load):
            return self._start.copy()  # E^-1 0 = 0: no solve
        return step_kernels.bridge_trial_step(  # type: ignore[no-any-return]
            self.kernel_factor,
            self.modal,
            self._start,
            np.ascontiguousarray(contact_load, dtype=np.float64),
        )

    def commit(self, u_new: NDArray[np.float64]) -> None:
        """Accept u_new as the end of the step (the state's arrays change in place)."""
        step_kernels.bridge_commit_step(
            self.dt_s,
            self.kernel_operators,
            self.kernel_state,
            np.ascontiguousarray(u_new, dtype=np.float64),
        )
