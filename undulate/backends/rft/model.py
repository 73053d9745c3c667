"""Generalized resistive force theory: a prescribed undulation in a drag-anisotropy landscape.

The model (docs/physics/rft.md derives every formula here and lists the paper's errors):

- Body: a slender filament of length L along x; body coordinate s in [-L/2, L/2] measured from
  its center X(t), the head at s = +L/2 (body point 0 of the trajectory record), the tail at
  s = -L/2. Lateral displacement y(s, t) = b sin(k s + omega t + phi0), k = 2 pi / lambda,
  omega = 2 pi / T: the wave travels from head to tail (toward -x), as in the paper's Methods,
  Eq. "BodyWaveEqn" (y0 sin 2 pi (x/lambda + omega t)).
- Medium: Gray-Hancock resistive force density (paper, Methods, Eq. "forceDensity"),
  f_x = (C_N - C_L) y' ydot - C_L U and f_y = -C_N ydot, to leading order in b, with a uniform
  longitudinal coefficient C_L and a normal coefficient C_N(x) = xi(x) C_L.
- Landscape: xi(x) = 1 + sum_j A_j sin(q_j x + psi_j) (paper Eq. 4, corrected: the base term
  has the boulder spacing a as its period, q = 2 pi / a, the perturbing term a / beta).
- Dynamics: no net force (overdamped), so the center moves at
  U = (b^2 k omega / L) int (xi(X + s) - 1) cos^2(k s + omega t + phi0) ds     (paper Eq. 3)
  which for each landscape term has the closed form below (`velocity_coefficients`).

Every function takes SI units; arrays broadcast over trials.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Gauss-Legendre nodes per quadrature panel; panels are at most a quarter of the shortest
#: wavelength in the integrand long, where 16 nodes integrate it to round-off.
NODES_PER_PANEL = 16


@dataclasses.dataclass(frozen=True)
class Landscape:
    """xi(x) = 1 + sum_j A_j sin(q_j x + psi_j): the drag anisotropy C_N / C_L along the channel.

    Attributes:
        amplitudes: (J,) A_j [-] (Delta for the base lattice, Gamma for the perturbing one).
        wavenumbers_per_m: (J,) q_j [1/m].
        phases_rad: (J,) psi_j [rad].
    """

    amplitudes: FloatArray
    wavenumbers_per_m: FloatArray
    phases_rad: FloatArray

    @classmethod
    def from_terms(cls, terms: list[tuple[float, float, float]]) -> Landscape:
        """From (amplitude, wavenumber [1/m], phase [rad]) triples; zero amplitudes are dropped."""
        kept = [term for term in terms if term[0] != 0.0]
        columns = np.array(kept, dtype=float).reshape(-1, 3).T
        return cls(columns[0].copy(), columns[1].copy(), columns[2].copy())

    @property
    def n_terms(self) -> int:
        """Number of sinusoidal terms J."""
        return int(self.amplitudes.shape[0])

    def xi(self, x_m: Any) -> FloatArray:
        """The anisotropy xi [-] at positions `x_m` [m] (any shape)."""
        x = np.asarray(x_m, dtype=float)[..., None]
        return 1.0 + np.sum(
            self.amplitudes * np.sin(self.wavenumbers_per_m * x + self.phases_rad), -1
        )

    def dxi_dx(self, x_m: Any) -> FloatArray:
        """The gradient d xi / dx [1/m] at positions `x_m` [m]."""
        x = np.asarray(x_m, dtype=float)[..., None]
        q = self.wavenumbers_per_m
        return np.sum(self.amplitudes * q * np.cos(q * x + self.phases_rad), -1)


@dataclasses.dataclass(frozen=True)
class Undulator:
    """The prescribed gait and the body of the RFT filament.

    Attributes:
        amplitude_m: lateral amplitude b [m].
        wavelength_m: body wavelength lambda [m].
        period_s: undulation period T [s].
        length_m: body length L [m].
        n_joints: N, the robot's joint count: the bending moment is computed at N joints
            that cut the filament into N+1 equal segments.
    """

    amplitude_m: float
    wavelength_m: float
    period_s: float
    length_m: float
    n_joints: int

    @property
    def k_per_m(self) -> float:
        """Body wavenumber k = 2 pi / lambda [1/m]."""
        return 2.0 * math.pi / self.wavelength_m

    @property
    def omega_rad_s(self) -> float:
        """Angular frequency omega = 2 pi / T [rad/s]."""
        return 2.0 * math.pi / self.period_s

    def joint_positions_m(self) -> FloatArray:
        """(N,) body coordinate s of the filament's joint m = 1..N [m], head first.

        The filament is cut into N+1 equal segments; joint m is the boundary
        s_m = L/2 - m L/(N+1) between segments m-1 and m.
        """
        n_modules = self.n_joints + 1
        return self.length_m / 2.0 - np.arange(1, n_modules) * self.length_m / n_modules

    def modules_on_wave_m(
        self, t_s: FloatArray, wave_phase_rad: float, pitch_m: float, n_modules: int
    ) -> FloatArray:
        """(T, n_modules) body coordinates s of a chain of modules laid along the wave.

        The robot's module centers, `pitch_m` apart in arc length along y(s, t) and centered
        (in arc length) on the body center, head first: module j sits at arc length
        ((n_modules - 1)/2 - j) pitch. For viewers, which draw the robot's modules at their
        true spacing; the filament of length L itself need not be as long as the chain.
        """
        table = _chain_table(self.amplitude_m, self.k_per_m, pitch_m, n_modules)
        theta = self.omega_rad_s * np.asarray(t_s, dtype=float)[:, None] + wave_phase_rad
        # s_j depends on the wave's phase theta alone, with period 2 pi: read it from the table
        where = np.mod(theta[..., 0], 2.0 * math.pi) * ((table.shape[0] - 1) / (2.0 * math.pi))
        below = np.minimum(where.astype(np.intp), table.shape[0] - 2)
        weight = (where - below)[..., None]
        return table[below] * (1.0 - weight) + table[below + 1] * weight

    def lateral_displacement_m(self, s_m: Any, t_s: Any, wave_phase_rad: Any) -> FloatArray:
        """y(s, t) = b sin(k s + omega t + phi0) [m] (broadcasting)."""
        return self.amplitude_m * np.sin(
            self.k_per_m * s_m + self.omega_rad_s * t_s + wave_phase_rad
        )

    def heading_rad(self, s_m: Any, t_s: Any, wave_phase_rad: Any) -> FloatArray:
        """Tangent angle of the centerline, arctan(dy/ds), toward the head [rad]."""
        slope = self.amplitude_m * self.k_per_m
        return np.arctan(
            slope * np.cos(self.k_per_m * s_m + self.omega_rad_s * t_s + wave_phase_rad)
        )


@functools.lru_cache(maxsize=64)
def _chain_table(amplitude_m: float, k_per_m: float, pitch_m: float, n_modules: int) -> FloatArray:
    """(M + 1, n_modules): the modules' body coordinates s_j at M + 1 wave phases over [0, 2 pi].

    Module j sits at arc length sigma_j = ((n_modules - 1)/2 - j) pitch from the body center, so
    its wave phase u solves E(u) - E(theta) = k sigma_j (`_arc_length_table`) and s_j = (u -
    theta)/k. That depends on theta only, periodically: tabulated once per body, a trial reads
    it by linear interpolation on a uniform grid instead of two searches per sample and module.
    With 8192 intervals the interpolation error is below 1e-7 m (tests/backends/rft).
    """
    k = k_per_m
    u_tab, e_tab = _arc_length_table((amplitude_m * k) ** 2)
    period = e_tab[-1]

    def arc(u: FloatArray) -> FloatArray:
        turns = np.floor(u / (2.0 * math.pi))
        return turns * period + np.interp(u - 2.0 * math.pi * turns, u_tab, e_tab)

    def phase_at(e: FloatArray) -> FloatArray:
        turns = np.floor(e / period)
        return 2.0 * math.pi * turns + np.interp(e - turns * period, e_tab, u_tab)

    theta = np.linspace(0.0, 2.0 * math.pi, 8193)[:, None]
    sigma = ((n_modules - 1) / 2.0 - np.arange(n_modules)) * pitch_m
    table = (phase_at(arc(theta) + k * sigma) - theta) / k
    table.flags.writeable = False
    return table


@functools.lru_cache(maxsize=64)
def _arc_length_table(stiffness: float) -> tuple[FloatArray, FloatArray]:
    """(u, E(u)) over one period: E(u) = int_0^u sqrt(1 + (b k)^2 cos^2 u') du', stiffness (b k)^2.

    Arc length in the wave phase u = k s + theta is sigma = (E(u) - E(theta)) / k; the table
    depends on the body only, so it is built once, not once per trial.
    """
    u_tab = np.linspace(0.0, 2.0 * math.pi, 8193)
    mid = np.sqrt(1.0 + stiffness * np.cos(0.5 * (u_tab[1:] + u_tab[:-1])) ** 2)
    e_tab = np.concatenate([[0.0], np.cumsum(mid * np.diff(u_tab))])
    u_tab.flags.writeable = False
    e_tab.flags.writeable = False
    return u_tab, e_tab


def segment_integral(wavenumber_per_m: Any, length_m: float) -> FloatArray:
    """S(kappa) = int_{-L/2}^{L/2} cos(kappa s) ds = L sinc(kappa L / 2 pi) [m].

    The odd part of sin(alpha + kappa s) integrates to zero over the symmetric body, so
    int sin(alpha + kappa s) ds = sin(alpha) S(kappa): the whole closed form rests on this.
    """
    kappa = np.asarray(wavenumber_per_m, dtype=float)
    return length_m * np.sinc(kappa * length_m / (2.0 * math.pi))


@dataclasses.dataclass(frozen=True)
class VelocityCoefficients:
    """The closed form of paper Eq. 3, term by term of the landscape.

    U = sum_j [P_j sin z_j + Q_j sin(z_j + tau) + R_j sin(z_j - tau)], z_j = q_j X + psi_j,
    tau = 2 omega t + 2 phi0. With c = b^2 k omega / L: P_j = c A_j S(q_j) / 2,
    Q_j = c A_j S(q_j + 2k) / 4, R_j = c A_j S(q_j - 2k) / 4 (`segment_integral`). Written
    with G = Q + R and H = Q - R: U = sum_j [sin z_j (P_j + G_j cos tau) + cos z_j H_j sin tau].

    Attributes:
        q_per_m, psi_rad: (J,) the landscape's wavenumbers [1/m] and phases [rad].
        p_m_s, g_m_s, h_m_s: (J,) P, G, H [m/s].
        tau_rate_rad_s: d tau / dt = 2 omega [rad/s].
    """

    q_per_m: FloatArray
    psi_rad: FloatArray
    p_m_s: FloatArray
    g_m_s: FloatArray
    h_m_s: FloatArray
    tau_rate_rad_s: float

    def kernel_arguments(
        self,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, float]:
        """(q, psi, P, G, H, d tau/dt) as the compiled kernels take them: contiguous arrays."""
        arrays = (self.q_per_m, self.psi_rad, self.p_m_s, self.g_m_s, self.h_m_s)
        q, psi, p, g, h = (np.ascontiguousarray(a, dtype=float) for a in arrays)
        return q, psi, p, g, h, float(self.tau_rate_rad_s)


def velocity_coefficients(landscape: Landscape, body: Undulator) -> VelocityCoefficients:
    """The closed-form coefficients of the center-of-mass velocity (see `VelocityCoefficients`)."""
    k, omega, length = body.k_per_m, body.omega_rad_s, body.length_m
    c = body.amplitude_m**2 * k * omega / length
    a, q = landscape.amplitudes, landscape.wavenumbers_per_m
    p = c * a * segment_integral(q, length) / 2.0
    q_plus = c * a * segment_integral(q + 2.0 * k, length) / 4.0
    q_minus = c * a * segment_integral(q - 2.0 * k, length) / 4.0
    return VelocityCoefficients(
        q_per_m=q.copy(),
        psi_rad=landscape.phases_rad.copy(),
        p_m_s=p,
        g_m_s=q_plus + q_minus,
        h_m_s=q_plus - q_minus,
        tau_rate_rad_s=2.0 * omega,
    )


def _tau(coefficients: VelocityCoefficients, t_s: Any, wave_phase_rad: Any) -> FloatArray:
    return coefficients.tau_rate_rad_s * np.asarray(t_s, dtype=float) + 2.0 * np.asarray(
        wave_phase_rad, dtype=float
    )


def velocity_closed_form(
    coefficients: VelocityCoefficients, x_m: Any, t_s: Any, wave_phase_rad: Any
) -> FloatArray:
    """U(X, t) [m/s], the closed form of paper Eq. 3 (broadcasting over X, t, phi0)."""
    c = coefficients
    tau = _tau(c, t_s, wave_phase_rad)[..., None]
    z = c.q_per_m * np.asarray(x_m, dtype=float)[..., None] + c.psi_rad
    terms = np.sin(z) * (c.p_m_s + c.g_m_s * np.cos(tau)) + np.cos(z) * c.h_m_s * np.sin(tau)
    return np.sum(terms, -1)


def acceleration_closed_form(
    coefficients: VelocityCoefficients, x_m: Any, t_s: Any, wave_phase_rad: Any
) -> FloatArray:
    """dU/dt along a trajectory, dU/dt = dU/dt|_X + dU/dX U [m/s^2] (for interpolation)."""
    c = coefficients
    tau = _tau(c, t_s, wave_phase_rad)[..., None]
    x = np.asarray(x_m, dtype=float)
    z = c.q_per_m * x[..., None] + c.psi_rad
    s, co, ct, st = np.sin(z), np.cos(z), np.cos(tau), np.sin(tau)
    u = np.sum(s * (c.p_m_s + c.g_m_s * ct) + co * c.h_m_s * st, -1)
    du_dx = np.sum(c.q_per_m * (co * (c.p_m_s + c.g_m_s * ct) - s * c.h_m_s * st), -1)
    du_dt = c.tau_rate_rad_s * np.sum(-s * c.g_m_s * st + co * c.h_m_s * ct, -1)
    return du_dt + du_dx * u


def _gauss_legendre(lo: Any, hi: Any, max_wavenumber_per_m: float) -> tuple[FloatArray, FloatArray]:
    """Composite Gauss-Legendre nodes and weights on [lo, hi] (lo may be an array).

    Returns nodes and weights of shape lo.shape + (n,): panels no longer than a quarter of the
    shortest wavelength 2 pi / max_wavenumber, NODES_PER_PANEL nodes each.
    """
    lo_a, hi_a = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
    span = float(np.max(hi_a - lo_a)) if lo_a.size else 0.0
    panel = 0.5 * math.pi / max(max_wavenumber_per_m, 1e-12)
    n_panels = max(2, math.ceil(span / panel))
    x, w = np.polynomial.legendre.leggauss(NODES_PER_PANEL)
    edges = np.linspace(0.0, 1.0, n_panels + 1)
    unit = (
        (edges[:-1, None] + edges[1:, None]) / 2 + (edges[1:, None] - edges[:-1, None]) / 2 * x
    ).ravel()
    unit_w = ((edges[1:, None] - edges[:-1, None]) / 2 * w).ravel()
    width = (hi_a - lo_a)[..., None]
    return lo_a[..., None] + width * unit, width * unit_w


def _integrand_wavenumber(landscape: Landscape, body: Undulator) -> float:
    q_max = float(np.max(np.abs(landscape.wavenumbers_per_m))) if landscape.n_terms else 0.0
    return q_max + 2.0 * body.k_per_m


def velocity_quadrature(
    landscape: Landscape, body: Undulator, x_m: Any, t_s: Any, wave_phase_rad: Any
) -> FloatArray:
    """U(X, t) [m/s] by Gauss-Legendre quadrature of paper Eq. 3 (the independent check)."""
    s, w = _gauss_legendre(
        -body.length_m / 2, body.length_m / 2, _integrand_wavenumber(landscape, body)
    )
    x = np.asarray(x_m, dtype=float)[..., None]
    t = np.asarray(t_s, dtype=float)[..., None]
    phase = np.asarray(wave_phase_rad, dtype=float)[..., None]
    k, omega = body.k_per_m, body.omega_rad_s
    integrand = (landscape.xi(x + s) - 1.0) * np.cos(k * s + omega * t + phase) ** 2
    return body.amplitude_m**2 * k * omega / body.length_m * np.sum(w * integrand, -1)


def acceleration_quadrature(
    landscape: Landscape, body: Undulator, x_m: Any, t_s: Any, wave_phase_rad: Any
) -> FloatArray:
    """dU/dt along a trajectory [m/s^2] by quadrature of the derivatives of paper Eq. 3."""
    s, w = _gauss_legendre(
        -body.length_m / 2, body.length_m / 2, _integrand_wavenumber(landscape, body)
    )
    x = np.asarray(x_m, dtype=float)[..., None]
    t = np.asarray(t_s, dtype=float)[..., None]
    phase = np.asarray(wave_phase_rad, dtype=float)[..., None]
    k, omega = body.k_per_m, body.omega_rad_s
    theta = k * s + omega * t + phase
    scale = body.amplitude_m**2 * k * omega / body.length_m
    u = scale * np.sum(w * (landscape.xi(x + s) - 1.0) * np.cos(theta) ** 2, -1)
    du_dx = scale * np.sum(w * landscape.dxi_dx(x + s) * np.cos(theta) ** 2, -1)
    du_dt = scale * np.sum(w * (landscape.xi(x + s) - 1.0) * (-omega) * np.sin(2.0 * theta), -1)
    return du_dt + du_dx * u


def lock_parameter(landscape: Landscape, body: Undulator, base_spacing_m: float) -> float:
    """The lock parameter epsilon = k |R_b| / omega of the base term q_b = 2 pi / a.

    The undulator phase-locks at V = lambda / T iff epsilon >= 1 (Gamma = 0, a = lambda/2,
    L a multiple of lambda/2). For L = lambda this is pi^2 b^2 Delta / lambda^2
    (docs/physics/rft.md, "Phase locking"). Returns 0 if the landscape has no base term.
    """
    q_b = 2.0 * math.pi / base_spacing_m
    base = np.isclose(landscape.wavenumbers_per_m, q_b, rtol=1e-12, atol=0.0)
    if not np.any(base):
        return 0.0
    c = velocity_coefficients(
        Landscape(
            landscape.amplitudes[base],
            landscape.wavenumbers_per_m[base],
            landscape.phases_rad[base],
        ),
        body,
    )
    r_b = (c.g_m_s - c.h_m_s) / 2.0
    return float(np.max(np.abs(r_b)) * body.k_per_m / body.omega_rad_s)


def _moment_kernel(z: FloatArray) -> NDArray[np.complex128]:
    """g(z) = int_0^1 v exp(i z v) dv, with its power series where z is small."""
    z = np.asarray(z, dtype=float)
    out = np.empty(z.shape, dtype=complex)
    small = np.abs(z) < 0.25
    zs = z[small]
    series = np.zeros(zs.shape, dtype=complex)
    term = np.ones(zs.shape, dtype=complex)
    for n in range(18):  # (iz)^n / (n! (n+2)); |z| < 1/4 leaves < 1e-20 after 18 terms
        series += term / (n + 2)
        term = term * (1j * zs) / (n + 1)
    out[small] = series
    zl = z[~small]
    out[~small] = (np.exp(1j * zl) * (1.0 - 1j * zl) - 1.0) / zl**2
    return out


def _head_moment_integrals(
    wavenumber_per_m: Any, joint_s_m: FloatArray, length_m: float
) -> NDArray[np.complex128]:
    """I(kappa, s_m) = int_{s_m}^{L/2} (s - s_m) exp(i kappa s) ds, shape kappa.shape + (N,)."""
    kappa = np.asarray(wavenumber_per_m, dtype=float)[..., None]
    arm = length_m / 2.0 - joint_s_m
    return np.exp(1j * kappa * joint_s_m) * arm**2 * _moment_kernel(kappa * arm)


@functools.lru_cache(maxsize=256)
def _joint_integrals(kappa_per_m: float, length_m: float, n_joints: int) -> NDArray[np.complex128]:
    """(N,) `_head_moment_integrals` at the joints of a body, computed once per body and kappa.

    They depend on neither the trial nor the time, and are most of a record's torque cost.
    """
    n_modules = n_joints + 1
    joints = length_m / 2.0 - np.arange(1, n_modules) * length_m / n_modules
    integrals = _head_moment_integrals(kappa_per_m, joints, length_m)
    integrals.flags.writeable = False
    return integrals


def _arm_integrals(
    body: Undulator,
) -> tuple[FloatArray, NDArray[np.complex128], NDArray[np.complex128]]:
    """Per joint: L/2 - s_m, int_{s_m}^{L/2} e^{iks} ds = (e^{ikL/2} - e^{iks_m})/ik, e^{iks_m}.

    What the lateral arm of the axial drag, int (sin(theta) - sin(theta_m)) ds, needs.
    """
    k, length = body.k_per_m, body.length_m
    joints = body.joint_positions_m()
    joint_phase = np.exp(1j * k * joints)
    return length / 2.0 - joints, (np.exp(0.5j * k * length) - joint_phase) / (1j * k), joint_phase


def bending_moments_closed_form(
    landscape: Landscape,
    body: Undulator,
    x_m: Any,
    u_m_s: Any,
    t_s: Any,
    wave_phase_rad: Any,
    drag_coefficient_N_s_per_m2: float,
) -> FloatArray:
    """Joint torques from the full normal slip [N·m] (docs/physics/rft.md, "Head torque").

        tau_m = -C_L int_{s_m}^{L/2} { (s - s_m) [xi ydot - (xi - 1) U y'] - U (y - y_m) } ds

    It is the moment about joint m of the resistive forces on the head-side part of the body, which
    the joint must supply to keep the prescribed shape (overdamped balance of that part), to
    first order in b at any U: the lateral force f_y = -C_N (ydot - U y') - C_L U y' (normal drag
    on the normal slip, plus the lateral share of the tangential drag) and the axial force
    f_x = -C_L U acting on the arm y - y_m. With ydot = b omega cos(theta), y' = b k cos(theta),
    the landscape enters only through the slip factor (omega - k U): a body locked at the wave
    speed U = omega/k feels no landscape, and its torque is a pure tone. Positive tau_m turns the
    tail-side module counterclockwise (+z) relative to the head side, i.e. drives alpha_m up.

    Args:
        landscape: the drag landscape xi.
        body: the undulator.
        x_m: center positions X [m], shape (..., T).
        u_m_s: center velocities U = dX/dt [m/s], x_m's shape.
        t_s: (T,) sample times [s].
        wave_phase_rad: phi0 [rad], shape x_m.shape[:-1] (one per trajectory).
        drag_coefficient_N_s_per_m2: C_L [N·s/m²]; the torques are linear in it.

    Returns:
        shape x_m.shape + (N,), column 0 the joint nearest the head.
    """
    k, omega, length = body.k_per_m, body.omega_rad_s, body.length_m
    x = np.asarray(x_m, dtype=float)
    velocity = np.broadcast_to(np.asarray(u_m_s, dtype=float), x.shape)[..., None]
    phase = np.asarray(wave_phase_rad, dtype=float)[..., None]
    u = np.exp(1j * (omega * np.asarray(t_s, dtype=float) + phase))
    u = np.broadcast_to(u, x.shape)[..., None]
    # int (s - s_m) cos(theta) ds and int (s - s_m) xi cos(theta) ds
    n = body.n_joints
    uniform = np.real(u * _joint_integrals(k, length, n))
    weighted = uniform
    for a_j, q_j, psi_j in zip(
        landscape.amplitudes, landscape.wavenumbers_per_m, landscape.phases_rad, strict=True
    ):
        v = np.exp(1j * (q_j * x + psi_j))[..., None]
        plus = _joint_integrals(float(q_j + k), length, n)
        minus = _joint_integrals(float(q_j - k), length, n)
        weighted = weighted + 0.5 * a_j * np.imag(v * u * plus + v * np.conj(u) * minus)
    arm, along, joint_phase = _arm_integrals(body)
    lateral = np.imag(u * along) - arm * np.imag(u * joint_phase)
    slip = omega - k * velocity
    return (
        -drag_coefficient_N_s_per_m2
        * body.amplitude_m
        * (omega * uniform + slip * (weighted - uniform) - velocity * lateral)
    )


def bending_moments_compiled(
    landscape: Landscape,
    body: Undulator,
    coefficients: VelocityCoefficients,
    x_m: FloatArray,
    t_s: FloatArray,
    wave_phase_rad: FloatArray,
    drag_coefficient_N_s_per_m2: float,
) -> FloatArray:
    """`bending_moments_closed_form` at U = `velocity_closed_form`, by the compiled kernel.

    x_m (n, T) center positions of n trials at the times t_s (T,), wave_phase_rad (n,); returns
    (n, T, N) [N·m]. Each trial's numbers are the same whatever trials it is computed with.
    """
    from undulate.backends.rft._torque_kernel import joint_torques

    k, length, n = body.k_per_m, body.length_m, body.n_joints
    arm, along, joint_phase = _arm_integrals(body)
    wavenumbers = landscape.wavenumbers_per_m
    x = np.ascontiguousarray(x_m, dtype=float)
    out = np.empty((*x.shape, n))
    joint_torques(
        x,
        np.ascontiguousarray(t_s, dtype=float),
        np.ascontiguousarray(wave_phase_rad, dtype=float),
        *coefficients.kernel_arguments(),
        np.ascontiguousarray(landscape.amplitudes, dtype=float),
        body.omega_rad_s,
        k,
        np.ascontiguousarray(_joint_integrals(k, length, n)),
        np.array([_joint_integrals(float(q + k), length, n) for q in wavenumbers]).reshape(-1, n),
        np.array([_joint_integrals(float(q - k), length, n) for q in wavenumbers]).reshape(-1, n),
        along,
        joint_phase,
        arm,
        -drag_coefficient_N_s_per_m2 * body.amplitude_m,
        out,
    )
    return out


def bending_moments_quadrature(
    landscape: Landscape,
    body: Undulator,
    x_m: Any,
    u_m_s: Any,
    t_s: Any,
    wave_phase_rad: Any,
    drag_coefficient_N_s_per_m2: float,
) -> FloatArray:
    """The same joint torques as `bending_moments_closed_form`, by quadrature of its integral."""
    joints = body.joint_positions_m()
    s, w = _gauss_legendre(
        joints, np.full_like(joints, body.length_m / 2), _integrand_wavenumber(landscape, body)
    )
    x = np.asarray(x_m, dtype=float)
    velocity = np.broadcast_to(np.asarray(u_m_s, dtype=float), x.shape)[..., None, None]
    x = x[..., None, None]
    t = np.asarray(t_s, dtype=float)[:, None, None]
    phase = np.asarray(wave_phase_rad, dtype=float)[..., None, None, None]
    b, k, omega = body.amplitude_m, body.k_per_m, body.omega_rad_s
    theta = k * s + omega * t + phase
    ydot, slope, y = b * omega * np.cos(theta), b * k * np.cos(theta), b * np.sin(theta)
    y_joint = b * np.sin(k * joints[:, None] + omega * t + phase)
    xi = landscape.xi(x + s)
    integrand = (s - joints[:, None]) * (xi * ydot - (xi - 1.0) * velocity * slope) - velocity * (
        y - y_joint
    )
    return -drag_coefficient_N_s_per_m2 * np.sum(w * integrand, -1)
