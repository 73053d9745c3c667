"""The compiled RFT integrator: DOP853 on the closed form, transcendentals once per step.

The velocity U depends on X only through the phases z_j = q_j X + psi_j (J of them) and on t
through tau = 2 omega t + 2 phi0. The kernel carries S_j = sin z_j, C_j = cos z_j as state:
inside a step they obey dS_j/dt = q_j U C_j, dC_j/dt = -q_j U S_j, which the Runge-Kutta
stages integrate with the position, so no stage evaluates a sine. After each step the phases
are advanced by angle addition, exp(i q_j (X + dX)) = exp(i q_j X) exp(i q_j dX), with the
small rotation exp(i q_j dX) from its Taylor series; every `resync` steps they are recomputed
exactly. The time phase tau advances by a fixed rotation per step the same way.

Numba compiles this module on first use and caches the machine code next to it. Loops run
over trials innermost, so the compiler vectorizes them; trials are taken in blocks that keep
the stage arrays in the L1 cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Largest |q dX| rotated by the Taylor series; beyond it the phase is recomputed exactly.
_ROTATION_LIMIT = 1.0


@njit(cache=True, inline="always")
def _rotation(theta: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """(cos theta, sin theta) for |theta| <= 1 from Taylor series of degree 20/21 (< 1e-19)."""
    t2 = theta * theta
    c = 1.0
    s = 1.0
    for n in range(20, 0, -2):
        c = 1.0 - t2 * c / (n * (n - 1))
        s = 1.0 - t2 * s / ((n + 1) * n)
    return c, theta * s


@njit(cache=True)
def integrate_phases(  # pragma: no cover - compiled
    x0: np.ndarray,
    tau0: np.ndarray,
    q: np.ndarray,
    psi: np.ndarray,
    p: np.ndarray,
    g: np.ndarray,
    hh: np.ndarray,
    tau_rate: float,
    step: float,
    n_steps: int,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    resync: int,
    block: int,
    x_out: np.ndarray,
    v_out: np.ndarray,
    acc_out: np.ndarray,
) -> None:
    """Fill x_out, v_out, acc_out (n_steps+1, n) for the trials x0, tau0 (n,).

    U = sum_j [S_j (p_j + g_j cos tau) + C_j hh_j sin tau] (model.VelocityCoefficients).
    """
    n = x0.shape[0]
    n_terms = q.shape[0]
    n_stages = b.shape[0]
    cos_stage = np.empty(n_stages)
    sin_stage = np.empty(n_stages)
    for i in range(n_stages):
        cos_stage[i] = math.cos(tau_rate * c[i] * step)
        sin_stage[i] = math.sin(tau_rate * c[i] * step)
    cos_step = math.cos(tau_rate * step)
    sin_step = math.sin(tau_rate * step)
    for start in range(0, n, block):
        m = min(block, n - start)
        x = np.empty(m)
        ct = np.empty(m)
        st = np.empty(m)
        sz = np.empty((n_terms, m))
        cz = np.empty((n_terms, m))
        s_st = np.empty((n_terms, m))
        c_st = np.empty((n_terms, m))
        k_x = np.empty((n_stages, m))
        k_s = np.empty((n_stages, n_terms, m))
        k_c = np.empty((n_stages, n_terms, m))
        u = np.empty(m)
        cts = np.empty(m)
        sts = np.empty(m)
        for i in range(m):
            x[i] = x0[start + i]
            ct[i] = math.cos(tau0[start + i])
            st[i] = math.sin(tau0[start + i])
            x_out[0, start + i] = x[i]
        for j in range(n_terms):
            for i in range(m):
                z = q[j] * x[i] + psi[j]
                sz[j, i] = math.sin(z)
                cz[j, i] = math.cos(z)
        for k in range(n_steps + 1):
            for stage in range(n_stages):
                for j in range(n_terms):
                    for i in range(m):
                        s_st[j, i] = sz[j, i]
                        c_st[j, i] = cz[j, i]
                    for prev in range(stage):
                        w = step * a[stage, prev]
                        if w != 0.0:
                            for i in range(m):
                                s_st[j, i] += w * k_s[prev, j, i]
                                c_st[j, i] += w * k_c[prev, j, i]
                for i in range(m):
                    cts[i] = ct[i] * cos_stage[stage] - st[i] * sin_stage[stage]
                    sts[i] = st[i] * cos_stage[stage] + ct[i] * sin_stage[stage]
                    u[i] = 0.0
                for j in range(n_terms):
                    for i in range(m):
                        u[i] += s_st[j, i] * (p[j] + g[j] * cts[i]) + c_st[j, i] * hh[j] * sts[i]
                for i in range(m):
                    k_x[stage, i] = u[i]
                for j in range(n_terms):
                    for i in range(m):
                        k_s[stage, j, i] = q[j] * u[i] * c_st[j, i]
                        k_c[stage, j, i] = -q[j] * u[i] * s_st[j, i]
                if stage == 0:
                    # Velocity and acceleration at the grid point, for interpolation.
                    for i in range(m):
                        v_out[k, start + i] = u[i]
                        acc = 0.0
                        for j in range(n_terms):
                            acc += q[j] * u[i] * (
                                cz[j, i] * (p[j] + g[j] * ct[i]) - sz[j, i] * hh[j] * st[i]
                            ) + tau_rate * (cz[j, i] * hh[j] * ct[i] - sz[j, i] * g[j] * st[i])
                        acc_out[k, start + i] = acc
                    if k == n_steps:
                        break
            if k == n_steps:
                break
            exact = (k + 1) % resync == 0
            for i in range(m):
                dx = 0.0
                for stage in range(n_stages):
                    dx += b[stage] * k_x[stage, i]
                dx *= step
                x[i] += dx
                x_out[k + 1, start + i] = x[i]
                for j in range(n_terms):
                    theta = q[j] * dx
                    if exact or abs(theta) > _ROTATION_LIMIT:
                        z = q[j] * x[i] + psi[j]
                        sz[j, i] = math.sin(z)
                        cz[j, i] = math.cos(z)
                    else:
                        cr, sr = _rotation(theta)
                        s_old = sz[j, i]
                        sz[j, i] = s_old * cr + cz[j, i] * sr
                        cz[j, i] = cz[j, i] * cr - s_old * sr
                if exact:
                    tau = tau0[start + i] + tau_rate * step * (k + 1)
                    ct[i] = math.cos(tau)
                    st[i] = math.sin(tau)
                else:
                    c_old = ct[i]
                    ct[i] = c_old * cos_step - st[i] * sin_step
                    st[i] = st[i] * cos_step + c_old * sin_step
