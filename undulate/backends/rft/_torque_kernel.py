"""The compiled joint torques of recorded RFT trials: `model.bending_moments_closed_form`.

The same closed form, sample by sample: the velocity U from `model.velocity_closed_form` at
the recorded position, then the moments from the joint integrals that depend on neither trial
nor time (computed once per body in `model`). In numpy the record's torques cost several times
its integration, because each trial is evaluated alone (numpy's complex arithmetic is not
bit-identical across array lengths, and a trial's record must not depend on its shard); here a
trial's numbers are computed by scalar code whatever it is batched with.

Numba compiles this module on first use and caches the machine code next to it.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numba import njit


@njit(cache=True)
def joint_torques(  # pragma: no cover - compiled
    x_m: np.ndarray,
    t_s: np.ndarray,
    wave_phase: np.ndarray,
    q: np.ndarray,
    psi: np.ndarray,
    p: np.ndarray,
    g: np.ndarray,
    hh: np.ndarray,
    tau_rate: float,
    amplitudes: np.ndarray,
    omega: float,
    k: float,
    uniform_integrals: np.ndarray,
    plus_integrals: np.ndarray,
    minus_integrals: np.ndarray,
    along: np.ndarray,
    joint_phase: np.ndarray,
    arm: np.ndarray,
    scale: float,
    out: np.ndarray,
) -> None:
    """Fill out (n, T, N) with the torques of trials at positions x_m (n, T) [N·m].

    q, psi, p, g, hh, tau_rate: `model.VelocityCoefficients`; amplitudes: the landscape's A_j.
    uniform_integrals (N,), plus_integrals and minus_integrals (J, N): the joint integrals at
    k, q_j + k and q_j - k; along, joint_phase (N,): the integral of exp(i k s) from each joint
    to the head, and exp(i k s_m); arm (N,): L/2 - s_m; scale: -C_L b.
    """
    n, n_samples = x_m.shape
    n_terms, n_joints = plus_integrals.shape
    uniform = np.empty(n_joints)
    weighted = np.empty(n_joints)
    # exp(i z) of each landscape term: its cosine and sine also give the velocity. cmath.exp of
    # an imaginary argument is exp(0) (cos z + i sin z), so this is the same number, computed once.
    terms = np.empty(n_terms, dtype=np.complex128)
    for i in range(n):
        for s in range(n_samples):
            x, t = x_m[i, s], t_s[s]
            tau = tau_rate * t + 2.0 * wave_phase[i]
            cos_tau, sin_tau = math.cos(tau), math.sin(tau)
            velocity = 0.0
            for j in range(n_terms):
                z = q[j] * x + psi[j]
                cos_z, sin_z = math.cos(z), math.sin(z)
                velocity += sin_z * (p[j] + g[j] * cos_tau) + cos_z * hh[j] * sin_tau
                terms[j] = complex(cos_z, sin_z)
            u = cmath.exp(1j * (omega * t + wave_phase[i]))
            for m in range(n_joints):
                uniform[m] = (u * uniform_integrals[m]).real
                weighted[m] = uniform[m]
            for j in range(n_terms):
                v = terms[j]
                half = 0.5 * amplitudes[j]
                vu, vu_conj = v * u, v * u.conjugate()
                for m in range(n_joints):
                    both = vu * plus_integrals[j, m] + vu_conj * minus_integrals[j, m]
                    weighted[m] += half * both.imag
            slip = omega - k * velocity
            for m in range(n_joints):
                lateral = (u * along[m]).imag - arm[m] * (u * joint_phase[m]).imag
                out[i, s, m] = scale * (
                    omega * uniform[m] + slip * (weighted[m] - uniform[m]) - velocity * lateral
                )
