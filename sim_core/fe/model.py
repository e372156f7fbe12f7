"""The assembled, constrained, prestressed structural model and its deck operators.

A :class:`StructuralModel` holds the sparse mass, stiffness and damping matrices
on the free DOFs (supports removed, constraint slaves eliminated) of the dead-load state
found by :func:`sim_core.fe.assembly.assemble`. Displacements ``u`` are measured from that
state. The equation of motion on the free DOFs is (Yau et al., eq. 12, bridge part)

    M u'' + C u' + K u = f,    f = H^T p for a point force p at a deck point,

with ``H = deck_point_operator(x, y)`` and C = C_d + alpha M + beta K (the springs'
dashpots plus Rayleigh damping). The cables' part of K uses Ernst's equivalent
modulus (eq. 11) at the current tensions; :meth:`StructuralModel.with_cable_tensions`
rebuilds it for the tensions T_f of the incremental-iterative time-domain solution.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from sim_core.fe.damping import rayleigh_ratio
from sim_core.fe.elements import cable_stiffness_many, ernst_modulus
from sim_core.fe.errors import FeError, ModelDefinitionError
from sim_core.fe.modal import ModalResult, classify, energy_shares, solve_eigen


class DeckRangeError(FeError, ValueError):
    """A deck station lies outside the deck."""


@dataclass(frozen=True)
class DeckNodes:
    """The nodes on the deck axis, ordered along +x.

    Attributes:
        x_m: station of each deck node along the deck axis (n_nodes,), m.
        dofs: free-DOF index of (ux, uy, uz, rx, ry, rz) at each node (n_nodes, 6), -1
            where the DOF is fixed or a constraint slave (not an independent unknown).
        length_m: tributary deck length of each node (n_nodes,), m (half of each adjacent
            element); the lengths sum to the deck length.
    """

    x_m: np.ndarray
    dofs: np.ndarray
    length_m: np.ndarray


@dataclass(frozen=True)
class CableData:
    """Per-cable data (n_cables,) of a model; see :class:`StructuralModel`.

    Attributes:
        nodes: end nodes (n_cables, 2).
        length_m: chord length, m.
        horizontal_length_m: horizontal projection L_h of the chord, m.
        area_m2: area A_c, m^2.
        youngs_pa: elastic modulus E_s, Pa.
        weight_per_m_n: weight per unit length w_c, N/m.
        tension_dead_n: dead-load tension T_i from shape finding, N.
    """

    nodes: np.ndarray
    length_m: np.ndarray
    horizontal_length_m: np.ndarray
    area_m2: np.ndarray
    youngs_pa: np.ndarray
    weight_per_m_n: np.ndarray
    tension_dead_n: np.ndarray
    unit: np.ndarray


class StructuralModel:
    """An assembled, constrained, prestressed model (built by ``assemble``).

    Attributes:
        n_dof: number of free DOFs.
        mass: mass matrix (n_dof, n_dof), kg and kg m^2.
        stiffness: tangent stiffness (n_dof, n_dof) of the dead-load state: elastic, plus
            geometric stiffness of the dead-load axial forces, with the cables at Ernst's
            modulus (eq. 11) of their current tensions; N/m, N, N m.
        damping: damping (n_dof, n_dof), C_d + alpha M + beta K, fixed at the dead-load
            state; N s/m, N s, N m s.
        dashpot_damping: the springs' dashpots C_d (n_dof, n_dof) alone.
        deck_length_m: length of the deck axis, m (the deck runs from x = 0 for a model
            whose first deck node is at the map origin).
        rayleigh_alpha: mass-proportional Rayleigh coefficient, 1/s.
        rayleigh_beta: stiffness-proportional Rayleigh coefficient, s.
        cable_tensions_dead_n: dead-load cable tensions T_i (n_cables,), N.
        cable_tensions_current_n: tensions (n_cables,) N at which ``stiffness`` was built.
        dead_load_displacement: static displacement (n_dof,) from the unstressed geometry
            under dead load and cable prestress (the deck's departure from its design line).
        beam_axial_forces_n: axial force of each beam element in the dead-load state
            (n_beams,), N, tension > 0.
        coords: node coordinates (n_nodes, 3), m, map axes.
        node_groups: group of each node (n_nodes,): deck, pylon, cable, other.
        transform: (6 n_nodes, n_dof) map from free DOFs to all nodal DOFs.
        n_elements: number of elements (beams, cables and springs).
    """

    def __init__(
        self,
        *,
        mass: sp.csr_matrix,
        stiffness_base: sp.csr_matrix,
        damping: sp.csr_matrix | None,
        transform: sp.csr_matrix,
        mass_full: sp.csr_matrix,
        coords: np.ndarray,
        node_groups: np.ndarray,
        deck_nodes: np.ndarray,
        cables: CableData,
        cable_tensions_n: np.ndarray,
        dead_load_displacement: np.ndarray,
        beam_axial_forces_n: np.ndarray,
        n_elements: int,
        rayleigh: tuple[float, float] = (0.0, 0.0),
        dashpot_damping: sp.csr_matrix | None = None,
    ) -> None:
        self.mass = mass.tocsr()
        self.transform = transform.tocsr()
        self.n_dof = int(mass.shape[0])
        self.coords = coords
        self.node_groups = node_groups
        self.n_elements = n_elements
        self.dead_load_displacement = dead_load_displacement
        self.beam_axial_forces_n = beam_axial_forces_n
        self._mass_full = mass_full.tocsr()
        self._stiffness_base = stiffness_base.tocsr()
        self._deck = np.asarray(deck_nodes, dtype=int)
        self._cables = cables
        self.cable_tensions_dead_n = cables.tension_dead_n
        self._build_cable_operators()
        self.rayleigh_alpha, self.rayleigh_beta = rayleigh
        self.cable_tensions_current_n = np.asarray(cable_tensions_n, float)
        self.stiffness = self._stiffness_at(self.cable_tensions_current_n)
        self.dashpot_damping = (
            dashpot_damping.tocsr()
            if dashpot_damping is not None
            else sp.csr_matrix((self.n_dof, self.n_dof))
        )
        self.damping = (
            damping.tocsr()
            if damping is not None
            else (
                self.dashpot_damping
                + self.rayleigh_alpha * self.mass
                + self.rayleigh_beta * self.stiffness
            ).tocsr()
        )
        deck_xyz = coords[self._deck]
        self.deck_length_m = float(deck_xyz[-1, 0] - deck_xyz[0, 0])
        self._deck_x = deck_xyz[:, 0]
        rows = (6 * self._deck[:, None] + np.arange(6)[None, :]).ravel()
        self._deck_t = self.transform[rows, :].tocsr()

    # -- cables ---------------------------------------------------------------------------
    def _build_cable_operators(self) -> None:
        c = self._cables
        n_c = c.nodes.shape[0]
        rows = (6 * c.nodes[:, :, None] + np.arange(3)[None, None, :]).reshape(n_c, 6)
        self._cable_gather = self.transform[rows.ravel(), :].tocsr()  # (6 n_c, n_dof)
        signs = np.hstack([-c.unit, c.unit])  # elongation = e . (u_j - u_i)
        select = sp.csr_matrix(
            (signs.ravel(), (np.repeat(np.arange(n_c), 6), np.arange(6 * n_c))),
            shape=(n_c, 6 * n_c),
        )
        self._elongation = (select @ self._cable_gather).tocsr()

    def _ernst_ea(self, tensions_n: np.ndarray) -> np.ndarray:
        c = self._cables
        e_eq = ernst_modulus(
            c.youngs_pa,
            c.area_m2,
            c.weight_per_m_n,
            c.horizontal_length_m,
            c.tension_dead_n,
            tensions_n,
        )
        return e_eq * c.area_m2

    def _stiffness_at(self, tensions_n: np.ndarray) -> sp.csr_matrix:
        c = self._cables
        n_c = c.nodes.shape[0]
        if n_c == 0:
            return self._stiffness_base
        ea = self._ernst_ea(tensions_n)
        blocks = cable_stiffness_many(c.unit * c.length_m[:, None], ea, tensions_n)
        # block diagonal, without the blocks' zero entries (as scipy's block_diag)
        k_cables = sp.bsr_matrix(
            (blocks, np.arange(n_c), np.arange(n_c + 1)), shape=(6 * n_c, 6 * n_c)
        ).tocsr()
        k_cables.eliminate_zeros()
        gather = self._cable_gather
        return (self._stiffness_base + gather.T @ k_cables @ gather).tocsr()

    @property
    def n_cables(self) -> int:
        """Number of stay cables."""
        return int(self._cables.nodes.shape[0])

    @property
    def cables(self) -> CableData:
        """Per-cable geometry, material and dead-load tension."""
        return self._cables

    def cable_tensions_n(self, u: np.ndarray) -> np.ndarray:
        """Cable tensions T_f (n_cables,) N at displacement ``u`` (n_dof,) from the dead-load
        state: T_f = T_i + (E_eq A / L) e . (u_j - u_i), with E_eq the Ernst modulus at the
        tensions the current stiffness was built with (a tangent update, eq. 11)."""
        u = np.asarray(u, float)
        if u.shape != (self.n_dof,):
            raise ModelDefinitionError(f"displacement shape {u.shape} is not ({self.n_dof},)")
        if self.n_cables == 0:
            return np.zeros(0)
        ea = self._ernst_ea(self.cable_tensions_current_n)
        return self._cables.tension_dead_n + ea / self._cables.length_m * (self._elongation @ u)

    def with_cable_tensions(self, tensions_n: np.ndarray) -> StructuralModel:
        """A copy whose stiffness uses the cables at tensions T_f (n_cables,) N: Ernst's
        secant modulus between T_i and T_f (eq. 11) and the string stiffness T_f / L.
        Mass and damping are unchanged."""
        t = np.asarray(tensions_n, float)
        if t.shape != (self.n_cables,):
            raise ModelDefinitionError(f"tension shape {t.shape} is not ({self.n_cables},)")
        other = copy.copy(self)
        other.cable_tensions_current_n = t.copy()
        other.stiffness = self._stiffness_at(t)
        return other

    # -- deck -----------------------------------------------------------------------------
    def deck_nodes(self) -> DeckNodes:
        """The deck-axis nodes: stations, free-DOF indices (-1 if not free), tributary
        lengths."""
        t = self._deck_t
        dofs = np.full(6 * self._deck.size, -1, dtype=int)
        for row in range(t.shape[0]):
            start, stop = t.indptr[row], t.indptr[row + 1]
            if stop - start == 1 and t.data[start] == 1.0:
                dofs[row] = t.indices[start]
        seg = np.diff(self._deck_x)
        length = np.zeros(self._deck.size)
        length[:-1] += 0.5 * seg
        length[1:] += 0.5 * seg
        return DeckNodes(
            x_m=self._deck_x - self._deck_x[0], dofs=dofs.reshape(-1, 6), length_m=length
        )

    def deck_point_operator(
        self, x_m: float, y_m: float, *, height_m: float = 0.0
    ) -> sp.csr_matrix:
        """(3, n_dof) operator H: H @ u = (ux, uy, uz) in map axes of a deck point.

        The point sits at station ``x_m`` along the deck axis (0 at the first deck node),
        lateral offset ``y_m`` (+ to the left) and ``height_m`` above the deck axis, rigidly
        attached to the axis: u_p = u_a + theta x r with r = (0, y, h), i.e.
        ux = ux_a + ry h - rz y, uy = uy_a - rx h, uz = uz_a + rx y. A positive torsion
        rotation rx (right-handed about +x) lifts the left side (y > 0). On each deck
        element, uy and uz of the axis follow the cubic Hermite shape functions (with
        rz = duy/dx and ry = -duz/dx), ux and rx are linear. H.T @ f turns a point force
        f (3,) N in map axes at that point into consistent nodal loads.

        Raises:
            DeckRangeError: ``x_m`` outside [0, deck_length_m].
        """
        return self.deck_point_operators(np.array([float(x_m)]), y_m, height_m=height_m)

    def deck_point_operators(
        self, x_m: np.ndarray, y_m: float, *, height_m: float = 0.0
    ) -> sp.csr_matrix:
        """The operators of :meth:`deck_point_operator` for S stations at once, stacked:
        (3 S, n_dof), rows 3 s .. 3 s + 2 for station ``x_m[s]``, built in one sparse product.

        Raises:
            DeckRangeError: a station outside [0, deck_length_m].
        """
        x = np.asarray(x_m, dtype=float).reshape(-1)
        outside = (x < -1e-9) | (x > self.deck_length_m + 1e-9) | ~np.isfinite(x)
        if np.any(outside):
            raise DeckRangeError(
                f"deck station x_m = {x[outside][0]!r} m is outside [0, {self.deck_length_m:g}] m"
            )
        xs = self._deck_x - self._deck_x[0]
        e = np.clip(np.searchsorted(xs, x, side="right") - 1, 0, xs.size - 2)
        length = xs[e + 1] - xs[e]
        s = (x - xs[e]) / length
        n1, n2 = 1.0 - s, s
        h1, h2 = 1 - 3 * s**2 + 2 * s**3, length * (s - 2 * s**2 + s**3)
        h3, h4 = 3 * s**2 - 2 * s**3, length * (-(s**2) + s**3)
        d1, d2 = (-6 * s + 6 * s**2) / length, 1 - 4 * s + 3 * s**2
        d3, d4 = (6 * s - 6 * s**2) / length, -2 * s + 3 * s**2
        y, h = float(y_m), float(height_m)
        count = x.size
        local = np.zeros((count, 3, 12))
        # Rows as in deck_point_operator: ux + h ry - y rz, uy - h rx, uz + y rx, with
        # ry = -duz/dx and rz = duy/dx over the 12 DOFs (node i, then node j).
        local[:, 0, 0], local[:, 0, 6] = n1, n2
        local[:, 0, 2], local[:, 0, 4] = -h * d1, h * d2
        local[:, 0, 8], local[:, 0, 10] = -h * d3, h * d4
        local[:, 0, 1], local[:, 0, 5] = -y * d1, -y * d2
        local[:, 0, 7], local[:, 0, 11] = -y * d3, -y * d4
        local[:, 1, 1], local[:, 1, 5], local[:, 1, 7], local[:, 1, 11] = h1, h2, h3, h4
        local[:, 1, 3], local[:, 1, 9] = -h * n1, -h * n2
        local[:, 2, 2], local[:, 2, 4], local[:, 2, 8], local[:, 2, 10] = h1, -h2, h3, -h4
        local[:, 2, 3], local[:, 2, 9] = y * n1, y * n2
        rows = np.broadcast_to(
            3 * np.arange(count)[:, None, None] + np.arange(3)[:, None], local.shape
        )
        cols = np.broadcast_to(6 * e[:, None, None] + np.arange(12)[None, None, :], local.shape)
        select = sp.csr_matrix(
            (local.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * count, self._deck_t.shape[0])
        )
        return sp.csr_matrix(select @ self._deck_t)

    # -- modes ----------------------------------------------------------------------------
    def modes(self, count: int) -> ModalResult:
        """The ``count`` lowest modes of the prestressed state, classified by the deck's
        modal kinetic energy (see :mod:`sim_core.fe.modal`), with their damping ratios.

        The ratio of mode i is the Rayleigh ratio alpha / (2 omega_i) + beta omega_i / 2
        plus the dashpots' phi_i^T C_d phi_i / (2 omega_i) (mass-normalised phi_i): the
        diagonal of the modal damping matrix (Chopra, *Dynamics of Structures*, section
        11.2), exact for classically damped models; dashpots that couple modes are
        non-classical damping, whose coupling terms this ratio leaves out."""
        freqs, shapes = solve_eigen(self.stiffness, self.mass, count)
        full = self.transform @ shapes
        shares = energy_shares(full, self._mass_full, self.node_groups)
        deck_rows = (6 * self._deck[:, None] + np.arange(6)[None, :3]).ravel()
        deck_part = full[deck_rows]
        if deck_part.size:
            pick = np.argmax(np.abs(deck_part), axis=0)
            sign = np.sign(deck_part[pick, np.arange(shapes.shape[1])])
            sign[sign == 0.0] = 1.0
            shapes = shapes * sign
        ratios = rayleigh_ratio(self.rayleigh_alpha, self.rayleigh_beta, freqs)
        if self.rayleigh_alpha == 0.0 and self.rayleigh_beta == 0.0:
            ratios = np.zeros_like(freqs)
        if self.dashpot_damping.nnz:
            modal_c = np.einsum("im,im->m", shapes, self.dashpot_damping @ shapes)
            ratios = ratios + modal_c / (4.0 * np.pi * freqs)
        return ModalResult(
            frequencies_hz=freqs,
            shapes=shapes,
            kinds=classify(shares),
            damping_ratios=ratios,
            energy_shares=shares,
        )

    def full_displacement(self, u: np.ndarray) -> np.ndarray:
        """Nodal displacements (n_nodes, 6) of all nodes from free DOFs ``u`` (n_dof,)."""
        return (self.transform @ np.asarray(u, float)).reshape(-1, 6)

    def deck_node_ids(self) -> np.ndarray:
        """Node ids of the deck axis (n_deck,), ordered along +x."""
        return self._deck.copy()

    def with_rayleigh(self, alpha: float, beta: float) -> StructuralModel:
        """A copy with damping C = C_d + alpha M + beta K (current K, the springs'
        dashpots C_d)."""
        other = copy.copy(self)
        other.rayleigh_alpha, other.rayleigh_beta = float(alpha), float(beta)
        other.damping = (self.dashpot_damping + alpha * self.mass + beta * self.stiffness).tocsr()
        return other
