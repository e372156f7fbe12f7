"""One coupled Newmark step of the bridge and the vehicles, and its parts.

Equations: :mod:`sim_core.vbi.bridge` (bridge increment), :mod:`sim_core.vehicle.model`
(the vehicles' closed-form step, ``VehicleGroup.response_terms``) and
:mod:`sim_core.vbi.coupling` (the iteration on the contact forces). Argument groups:

* ``ops`` = (is_dense, dense (3, n, n), indptr, indices, data (3, nnz)): the bridge's
  mass, damping and tangent stiffness, dense (modal) or CSR on their common sparsity
  pattern (full), see :mod:`sim_core.kernels.linalg`;
* ``fac``: the effective matrix's inverse (dense) or LU factors (full), as
  :func:`sim_core.kernels.linalg.solve` takes them;
* ``state`` = (u, u', u'', r) (n,) each, updated in place;
* contact rows ``(index, value)`` (P, k): dense rows (k = n, ``index`` unused) when
  ``is_dense``, else padded sparse rows;
* vehicles: ``lanes`` (L, 10) int: n_veh, n_dof, n_e, first vehicle, first state entry,
  first contact, and the offsets in ``mats`` of the response map (6 + 3 n, n + n_e),
  contact-to-q map P (n_e, n), force feedback S (n_e, n_e), yaw map and static wheel
  loads (n_e,) each; states (3, sum n_veh n_dof): q, q', q'' flat, in place; ``kc`` (2, P)
  the contacts' element stiffness and damping.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sim_core.kernels._jit import helper, kernel
from sim_core.kernels.linalg import dot, matvec, matvec_t, solve
from sim_core.kernels.wind import buffeting

# Columns of the ``lanes`` table.
N_VEH, N_DOF, N_E, VEH0, DOF0, CON0, RESPONSE, TO_Q, FEEDBACK, YAW, STATIC = range(11)
LANE_COLUMNS = 11


@helper
def bridge_begin(dt: float, ops: Any, fac: Any, state: Any, load: Any, start: Any) -> None:
    """``start = u + E^-1 (p - r + M (4/dt u' + u'') + C u')`` (the step's fixed load)."""
    is_dense, dense, indptr, indices, data = ops
    u, v, a, r = state
    n = u.size
    x = np.empty(n)
    for k in range(n):
        x[k] = 4.0 / dt * v[k] + a[k]
    mx = np.empty(n)
    matvec(is_dense, dense[0], indptr, indices, data[0], x, mx)
    cv = np.empty(n)
    matvec(is_dense, dense[1], indptr, indices, data[1], v, cv)
    rhs = np.empty(n)
    for k in range(n):
        rhs[k] = load[k] - r[k] + mx[k] + cv[k]
    solve(is_dense, fac, rhs, x, mx)
    for k in range(n):
        start[k] = u[k] + mx[k]


@helper
def bridge_trial(fac: Any, is_dense: bool, start: Any, contact_load: Any, out: Any) -> None:
    """``out = start + E^-1 contact_load``."""
    n = start.size
    du = np.empty(n)
    work = np.empty(n)
    solve(is_dense, fac, contact_load, work, du)
    for k in range(n):
        out[k] = start[k] + du[k]


@helper
def bridge_commit(dt: float, ops: Any, state: Any, u_new: Any) -> None:
    """Newmark's end-of-step velocity and acceleration, ``r += K_t (u_new - u)``."""
    is_dense, dense, indptr, indices, data = ops
    u, v, a, r = state
    n = u.size
    du = np.empty(n)
    for k in range(n):
        du[k] = u_new[k] - u[k]
    kdu = np.empty(n)
    matvec(is_dense, dense[2], indptr, indices, data[2], du, kdu)
    for k in range(n):
        a[k] = 4.0 / dt**2 * du[k] - 4.0 / dt * v[k] - a[k]
        v[k] = 2.0 / dt * du[k] - v[k]
        r[k] += kdu[k]
        u[k] = u_new[k]


@kernel
def bridge_begin_step(dt: float, ops: Any, fac: Any, state: Any, load: Any, start: Any) -> None:
    """:func:`bridge_begin` from Python."""
    bridge_begin(dt, ops, fac, state, load, start)


@kernel
def bridge_trial_step(fac: Any, is_dense: bool, start: Any, contact_load: Any) -> Any:
    """:func:`bridge_trial` from Python: the end-of-step u (n,)."""
    out = np.empty(start.size)
    bridge_trial(fac, is_dense, start, contact_load, out)
    return out


@kernel
def bridge_commit_step(dt: float, ops: Any, state: Any, u_new: Any) -> None:
    """:func:`bridge_commit` from Python."""
    bridge_commit(dt, ops, state, u_new)


# -- contact rows ------------------------------------------------------------------------
@helper
def interpolate(table: Any, row: Any, s: Any, on: Any, sign: Any, out: Any) -> None:
    """Dense contact rows ``out[p] = sign_p ((1 - s_p) T[row_p] + s_p T[row_p + 1])`` on the
    deck, zero off it; ``table`` (R, n), the rest (P,)."""
    for p in range(row.size):
        target = out[p]
        if not on[p]:
            target[:] = 0.0
            continue
        left = table[row[p]]
        right = table[row[p] + 1]
        weight = s[p]
        rest = 1.0 - weight
        for k in range(target.size):
            target[k] = left[k] * rest + right[k] * weight
        if sign[p] != 1.0:
            for k in range(target.size):
                target[k] = target[k] * sign[p]


@kernel
def row_weights(
    x: Any,
    length: float,
    step: float,
    stations: int,
    which: Any,
    on: Any,
    row: Any,
    weight: Any,
) -> None:
    """Points (N,) at stations x on a table of ``stations`` rows ``step`` apart over
    [0, length]: on the deck, the left row ``which * stations + j`` of their offset table
    ``which`` and the weight s of the right one (position ``x / step = j + s``, clipped)."""
    for p in range(x.size):
        xp = x[p]
        on[p] = xp >= 0.0 and xp <= length
        position = min(max(xp, 0.0), length) / step
        j = min(int(position), stations - 2)
        weight[p] = position - j
        row[p] = which[p] * stations + j if on[p] else 0


@kernel
def interpolate_rows(table: Any, row: Any, s: Any, on: Any, sign: Any, out: Any) -> None:
    """:func:`interpolate` from Python."""
    interpolate(table, row, s, on, sign, out)


@helper
def gather_some(
    is_dense: bool, index: Any, value: Any, on: Any, u: Any, which: Any, out: Any
) -> None:
    """``out[i] = (G u)[which[i]]`` (C,) for the rows ``(index, value)``, zero where ``on``
    is false (the rows are zero off the deck)."""
    for i in range(which.size):
        p = which[i]
        if not on[p]:
            out[i] = 0.0
        elif is_dense:
            out[i] = dot(value[p], u)
        else:
            acc = 0.0
            for k in range(value.shape[1]):
                acc += value[p, k] * u[index[p, k]]
            out[i] = acc


@helper
def gather(is_dense: bool, index: Any, value: Any, on: Any, u: Any, out: Any) -> None:
    """``out = G u`` (P,): :func:`gather_some` of every row."""
    gather_some(is_dense, index, value, on, u, np.arange(out.size), out)


@kernel
def probe_displacements(
    table: Any, row: Any, weight: Any, on: Any, sign: Any, u: Any, value: Any
) -> Any:
    """Dense rows of points (K, P) formed by :func:`interpolate` and gathered with the
    states u (K, n), one state per row: (K, P) displacements (``value`` (P, n) is scratch)."""
    out = np.empty(row.shape)
    no_index = np.zeros((1, 1), dtype=np.intp)
    for b in range(row.shape[0]):
        interpolate(table, row[b], weight[b], on[b], sign, value)
        gather(True, no_index, value, on[b], u[b], out[b])
    return out


@helper
def scatter(is_dense: bool, index: Any, value: Any, on: Any, force: Any, out: Any) -> None:
    """``out = G^T f`` (n,) for point forces (P,) (rows off the deck are zero)."""
    n = out.size
    acc = np.zeros(n)
    for p in range(force.size):
        if not on[p]:
            continue
        fp = force[p]
        if is_dense:
            for k in range(n):
                acc[k] += value[p, k] * fp
        else:
            for k in range(value.shape[1]):
                acc[index[p, k]] += value[p, k] * fp
    out[:] = acc


@kernel
def gather_rows(is_dense: bool, index: Any, value: Any, on: Any, u: Any) -> Any:
    """:func:`gather` from Python."""
    out = np.empty(value.shape[0])
    gather(is_dense, index, value, on, u, out)
    return out


@kernel
def scatter_rows(is_dense: bool, index: Any, value: Any, on: Any, force: Any, n: int) -> Any:
    """:func:`scatter` from Python (n unknowns)."""
    out = np.empty(n)
    scatter(is_dense, index, value, on, force, out)
    return out


# -- vehicles ----------------------------------------------------------------------------
@helper
def vehicle_terms(
    lane: Any, mats: Any, loads: Any, q: Any, v: Any, a: Any, q0: Any, f0: Any, constant: Any
) -> None:
    """One lane's closed-form step terms: q0 (its vehicles' state entries of the flat
    (sum n_veh n,) array), f0 and the road force's constant part (its contacts' entries)."""
    nv, n, ne = lane[N_VEH], lane[N_DOF], lane[N_E]
    veh0, dof0, con0 = lane[VEH0], lane[DOF0], lane[CON0]
    rm, yaw, static = lane[RESPONSE], lane[YAW], lane[STATIC]
    width = n + ne
    row = np.empty(width)
    for i in range(nv):
        row[:] = 0.0
        load = loads[veh0 + i]
        at = dof0 + i * n
        for j in range(6 + 3 * n):
            if j < 6:
                x = load[j]
            elif j < 6 + n:
                x = q[at + j - 6]
            elif j < 6 + 2 * n:
                x = v[at + j - 6 - n]
            else:
                x = a[at + j - 6 - 2 * n]
            base = rm + j * width
            for k in range(width):
                row[k] += x * mats[base + k]
        for k in range(n):
            q0[at + k] = row[k]
        c_at = con0 + i * ne
        for e in range(ne):
            f0[c_at + e] = row[n + e]
            constant[c_at + e] = load[5] * mats[yaw + e] - mats[static + e]


@helper
def vehicle_feedback(lane: Any, mats: Any, z: Any, out: Any) -> None:
    """``out += z S`` vehicle by vehicle for one lane's contacts."""
    nv, ne, con0, fb = lane[N_VEH], lane[N_E], lane[CON0], lane[FEEDBACK]
    for i in range(nv):
        at = con0 + i * ne
        for e in range(ne):
            ze = z[at + e]
            base = fb + e * ne
            for f in range(ne):
                out[at + f] += ze * mats[base + f]


@helper
def vehicle_commit(
    dt: float, lane: Any, mats: Any, q0: Any, z: Any, q: Any, v: Any, a: Any
) -> None:
    """The lane's state at the step's end, ``q = q0 + z P`` and Newmark's q', q''."""
    nv, n, ne = lane[N_VEH], lane[N_DOF], lane[N_E]
    dof0, con0, to_q = lane[DOF0], lane[CON0], lane[TO_Q]
    q_new = np.empty(n)
    for i in range(nv):
        at = dof0 + i * n
        c_at = con0 + i * ne
        for k in range(n):
            q_new[k] = q0[at + k]
        for e in range(ne):
            ze = z[c_at + e]
            base = to_q + e * n
            for k in range(n):
                q_new[k] += ze * mats[base + k]
        for k in range(n):
            dq = q_new[k] - q[at + k]
            a[at + k] = 4.0 / dt**2 * dq - 4.0 / dt * v[at + k] - a[at + k]
            v[at + k] = 2.0 / dt * dq - v[at + k]
            q[at + k] = q_new[k]


@kernel
def vehicle_response_terms(
    lane: Any, mats: Any, loads: Any, q: Any, v: Any, a: Any
) -> tuple[Any, Any, Any]:
    """:func:`vehicle_terms` of one lane from Python: q0 (n_veh n,), f0, constant."""
    contacts = lane[N_VEH] * lane[N_E]
    q0 = np.empty(q.size)
    f0 = np.empty(contacts)
    constant = np.empty(contacts)
    vehicle_terms(lane, mats, loads, q, v, a, q0, f0, constant)
    return q0, f0, constant


@kernel
def vehicle_commit_response(
    dt: float, lane: Any, mats: Any, q0: Any, z: Any, q: Any, v: Any, a: Any
) -> None:
    """:func:`vehicle_commit` of one lane from Python (q, v, a updated in place)."""
    vehicle_commit(dt, lane, mats, q0, z, q, v, a)


# -- the coupled step --------------------------------------------------------------------
@helper
def deck_wind(wind: Any, wops: Any, u: Any, v: Any, out: Any) -> None:
    """Generalized buffeting load (n,) for the deck state (u, v): the deck rows
    ``W`` (3 n_nodes, n) give (y, z, rx) per node; forces by :func:`buffeting`; ``W^T f``."""
    params, tables, length, gust_u, gust_w = wind
    is_dense, w_d, w_p, w_i, w_x = wops
    nodes = length.size
    # Kinematics: rx of u, and (uy, uz, rx) of v, per node (rows 3 i .. 3 i + 2 of W).
    rows_u = np.empty(nodes, dtype=np.intp)
    for i in range(nodes):
        rows_u[i] = 3 * i + 2
    ku = np.empty(nodes)
    kv = np.empty(3 * nodes)
    if is_dense:
        for i in range(nodes):
            ku[i] = dot(w_d[rows_u[i]], u)
    else:
        for i in range(nodes):
            r = rows_u[i]
            acc = 0.0
            for j in range(w_p[r], w_p[r + 1]):
                acc += w_x[j] * u[w_i[j]]
            ku[i] = acc
    matvec(is_dense, w_d, w_p, w_i, w_x, v, kv)
    rx = ku
    vy = np.empty(nodes)
    vz = np.empty(nodes)
    vrx = np.empty(nodes)
    for i in range(nodes):
        vy[i] = kv[3 * i]
        vz[i] = kv[3 * i + 1]
        vrx[i] = kv[3 * i + 2]
    fy = np.empty(nodes)
    fz = np.empty(nodes)
    mx = np.empty(nodes)
    buffeting(params, tables, length, gust_u, gust_w, rx, vy, vz, vrx, fy, fz, mx)
    f = np.empty(3 * nodes)
    for i in range(nodes):
        f[3 * i] = fy[i]
        f[3 * i + 1] = fz[i]
        f[3 * i + 2] = mx[i]
    matvec_t(is_dense, w_d, w_p, w_i, w_x, f, out)


@kernel
def deck_wind_load(wind: Any, wops: Any, u: Any, v: Any) -> Any:
    """:func:`deck_wind` from Python."""
    out = np.empty(u.size)
    deck_wind(wind, wops, u, v, out)
    return out


@helper
def coupled_step(
    dt: float,
    tolerance: float,
    max_iterations: int,
    ops: Any,
    fac: Any,
    state: Any,
    use_wind: bool,
    wind: Any,
    wops: Any,
    load: Any,
    rows: Any,
    previous: Any,
    dense_rows: Any,
    on_deck: Any,
    previous_on: Any,
    road_z: Any,
    kc: Any,
    lanes: Any,
    mats: Any,
    loads: Any,
    vehicles: Any,
    forces: Any,
    z: Any,
) -> tuple[int, float, bool]:
    """One coupled step (see :class:`sim_core.vbi.coupling.CoupledSolver`): the bridge's
    fixed load (``load`` plus, with ``use_wind``, the buffeting of the step's start), the
    vehicles' closed-form terms, the iteration on the contact forces, then both commits.

    ``rows`` and ``previous`` = (index, value) of the step's end and start; with
    ``is_dense`` the step's end rows are first formed in ``rows[1]`` by :func:`interpolate`
    from ``dense_rows`` = (table, left row, weight, sign). Returns (vehicle solves, final
    relative force change, converged); ``forces`` and ``z`` (P,) hold the last iteration's
    contact forces and z = k r + c r'. On failure nothing is committed.
    """
    is_dense = ops[0]
    u_n, v_n = state[0], state[1]
    n = u_n.size
    contacts = forces.size
    index, value = rows
    p_index, p_value = previous
    if is_dense:
        table, table_row, weight, sign = dense_rows
        interpolate(table, table_row, weight, on_deck, sign, value)
    fixed = np.empty(n)
    if use_wind:
        deck_wind(wind, wops, u_n, v_n, fixed)
        for k in range(n):
            fixed[k] += load[k]
    else:
        fixed[:] = load
    start = np.empty(n)
    bridge_begin(dt, ops, fac, state, fixed, start)
    vq, vv, va = vehicles[0], vehicles[1], vehicles[2]
    k_el, c_el = kc[0], kc[1]
    q0 = np.empty(vq.size)
    f0 = np.empty(contacts)
    g0 = np.empty(contacts)
    for lane in range(lanes.shape[0]):
        vehicle_terms(lanes[lane], mats, loads, vq, vv, va, q0, f0, g0)
    for p in range(contacts):
        g0[p] = g0[p] - f0[p]
    a_n = state[2]
    u = np.empty(n)
    offset = np.empty(n)
    scale = 2.0 / dt
    for k in range(n):
        u[k] = u_n[k] + dt * v_n[k] + 0.25 * dt**2 * a_n[k]
        offset[k] = -(scale * u_n[k] + v_n[k])
    z_const = np.empty(contacts)
    gather(is_dense, index, value, on_deck, offset, z_const)
    z_gain = np.empty(contacts)
    z_prev_gain = np.empty(contacts)
    for p in range(contacts):
        z_const[p] = road_z[p] + c_el[p] * z_const[p]
        z_gain[p] = k_el[p] + c_el[p] * (scale + 1.0 / dt)
        z_prev_gain[p] = c_el[p] / dt
    on = np.flatnonzero(on_deck)
    forces_prev = np.empty(on.size)
    g = np.empty(contacts)
    gp = np.empty(contacts)
    contact_load = np.empty(n)
    residual = 0.0
    iterations = 0
    converged = True
    while True:
        iterations += 1
        gather(is_dense, index, value, on_deck, u, g)
        gather(is_dense, p_index, p_value, previous_on, u, gp)
        for p in range(contacts):
            zp = z_gain[p] * g[p]
            zp -= z_prev_gain[p] * gp[p]
            zp += z_const[p]
            z[p] = zp
            forces[p] = g0[p] - zp
        for lane in range(lanes.shape[0]):
            vehicle_feedback(lanes[lane], mats, z, forces)
        if on.size == 0:
            # No wheel on the deck: the vehicles do not depend on the bridge.
            u[:] = start
            break
        if iterations > 1:
            change = 0.0
            size = 0.0
            for j in range(on.size):
                fj = forces[on[j]]
                d = fj - forces_prev[j]
                change += d * d
                size += fj * fj
            residual = math.sqrt(change) / math.sqrt(size)
            if residual < tolerance:
                break
        if iterations >= max_iterations:
            converged = False
            break
        scatter(is_dense, index, value, on_deck, forces, contact_load)
        bridge_trial(fac, is_dense, start, contact_load, u)
        for j in range(on.size):
            forces_prev[j] = forces[on[j]]
    if not converged:
        return iterations, residual, False
    for lane in range(lanes.shape[0]):
        vehicle_commit(dt, lanes[lane], mats, q0, z, vq, vv, va)
    bridge_commit(dt, ops, state, u)
    return iterations, residual, True


@kernel
def coupled_steps(
    count: int,
    first_row: int,
    parity: int,
    dt: float,
    tolerance: float,
    max_iterations: int,
    ops: Any,
    fac: Any,
    state: Any,
    use_wind: bool,
    wind: Any,
    wops: Any,
    first_gusts: Any,
    gusts: Any,
    load: Any,
    sparse_rows: Any,
    previous: Any,
    row_buffers: Any,
    dense_rows: Any,
    on_deck: Any,
    previous_on: Any,
    road_z: Any,
    kc: Any,
    lanes: Any,
    mats: Any,
    loads: Any,
    vehicles: Any,
    forces: Any,
    z: Any,
    iterations: Any,
    record_u: Any,
    record_vehicles: Any,
    record_which: Any,
    record_contacts: Any,
) -> tuple[int, float, bool]:
    """Up to ``count`` consecutive :func:`coupled_step` calls on a block of tabulated
    inputs, the first at the block's row ``first_row`` (the rows of the steps' ends); the
    same arithmetic as one call per step.

    Per step j (row ``r = first_row + j``):

    * the deck gusts of the step's start: ``first_gusts`` = (u, w) (n_nodes,) for j = 0,
      else ``gusts`` = (u, w) (B, n_nodes) at row r - 1 (``wind`` = the buffeting
      kernel's params, tables and tributary lengths, ``wops`` the deck rows, as
      :func:`coupled_step` takes them);
    * the contact rows of the step's end: ``sparse_rows`` = (index, value) (B, P, k) at
      row r (full model), or formed by the kernel in ``row_buffers[(parity + j) % 2]``
      (P, n) from ``dense_rows`` = (table, left rows (B, P), weights (B, P), sign)
      (modal basis); those of its start: ``previous`` = (index, value) for j = 0, else
      the step j - 1's;
    * ``on_deck``, ``road_z`` (B, P) and ``loads`` (B, sum n_veh, 6) at row r;
      ``previous_on`` (P,) for j = 0;
    * ``iterations[j]`` gets the step's vehicle solves; with ``record_u`` (count, n) and
      ``record_vehicles`` (count, 3, sum n_veh n_dof) not empty, the bridge's u and the
      vehicles' q, q', q'' at the step's end, and in ``record_contacts`` (count, C) the
      deck displacements ``G u`` at the contacts ``record_which`` (C,) (as
      :func:`gather` gives them).

    Returns (steps taken, the last step's relative force change, converged): it stops at
    the first step whose iteration does not converge, which commits nothing.
    """
    is_dense = ops[0]
    params, tables, length = wind
    table, table_row, weight, sign = dense_rows
    index, value = sparse_rows
    p_index, p_value = previous
    recording = record_u.shape[0] > 0
    residual = 0.0
    for j in range(count):
        r = first_row + j
        if j == 0:
            gust_u, gust_w = first_gusts
            prev_on = previous_on
        else:
            gust_u, gust_w = gusts[0][r - 1], gusts[1][r - 1]
            prev_on = on_deck[r - 1]
        if is_dense:
            current = (p_index, row_buffers[(parity + j) % 2])
            before = (p_index, p_value) if j == 0 else (p_index, row_buffers[(parity + j - 1) % 2])
            rows_dense = (table, table_row[r], weight[r], sign)
        else:
            current = (index[r], value[r])
            before = (p_index, p_value) if j == 0 else (index[r - 1], value[r - 1])
            rows_dense = (table, table_row[0], weight[0], sign)
        solves, residual, converged = coupled_step(
            dt,
            tolerance,
            max_iterations,
            ops,
            fac,
            state,
            use_wind,
            (params, tables, length, gust_u, gust_w),
            wops,
            load,
            current,
            before,
            rows_dense,
            on_deck[r],
            prev_on,
            road_z[r],
            kc,
            lanes,
            mats,
            loads[r],
            vehicles,
            forces,
            z,
        )
        iterations[j] = solves
        if not converged:
            return j, residual, False
        if recording:
            record_u[j, :] = state[0]
            record_vehicles[j, :, :] = vehicles
            gather_some(
                is_dense,
                current[0],
                current[1],
                on_deck[r],
                state[0],
                record_which,
                record_contacts[j],
            )
    return count, residual, True
