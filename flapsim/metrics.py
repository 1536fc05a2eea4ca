"""Metrics of one steady wingbeat, in SI units."""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from .steady import Orbit

SAMPLES_PER_INTERVAL = 16
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(10)

UNITS = {
    "thorax_amplitude": "m", "wingtip_amplitude": "m", "energy_input": "J",
    "peak_power": "W", "mean_power": "W", "peak_aero_force": "N",
    "mean_rectified_aero_force": "N", "potential_energy_max": "J", "potential_energy_min": "J",
    "thorax_potential_energy_max": "J", "wing_potential_energy_max": "J",
    "kinetic_energy_max": "J", "dissipated_energy": "J", "energy_balance_residual": "1",
    "thorax_phase_lag": "rad", "wingtip_phase_lag": "rad", "natural_frequencies": "Hz",
    "youngs_modulus": "Pa",
}
DESCRIPTIONS = {
    "thorax_amplitude": "thorax displacement amplitude, half the peak-to-peak x",
    "wingtip_amplitude": "wingtip deflection amplitude W(L), half its peak-to-peak",
    "energy_input": "input energy per wingbeat, the integral of |F dx/dt| over one period",
    "peak_power": "peak of the muscle power F dx/dt",
    "mean_power": "mean of the muscle power F dx/dt over a wingbeat",
    "peak_aero_force": "peak aerodynamic force, both wings",
    "mean_rectified_aero_force": "mean of |aerodynamic force| over a wingbeat, both wings",
    "potential_energy_max": "largest potential energy (thorax spring and both wings)",
    "potential_energy_min": "smallest potential energy over the wingbeat",
    "thorax_potential_energy_max": "largest potential energy of the thorax spring",
    "wing_potential_energy_max": "largest strain energy of both wings",
    "kinetic_energy_max": "largest kinetic energy",
    "dissipated_energy": "energy the drag dissipates per wingbeat",
    "energy_balance_residual": "|net work of all forces over a wingbeat| / energy_input",
    "thorax_phase_lag": "phase lag of x behind the muscle force (first harmonic)",
    "wingtip_phase_lag": "phase lag of W(L) behind x (first harmonic)",
    "natural_frequencies": "linear natural frequencies of the coupled system about rest",
    "youngs_modulus": "Young's modulus of the wing",
}


@dataclass(frozen=True)
class Metrics:
    """Metrics of one steady wingbeat.  Units in :data:`UNITS`; both wings are counted."""

    thorax_amplitude: float
    wingtip_amplitude: float
    energy_input: float
    peak_power: float
    mean_power: float
    peak_aero_force: float
    mean_rectified_aero_force: float
    potential_energy_max: float
    potential_energy_min: float
    thorax_potential_energy_max: float
    wing_potential_energy_max: float
    kinetic_energy_max: float
    dissipated_energy: float
    energy_balance_residual: float
    thorax_phase_lag: float
    wingtip_phase_lag: float
    natural_frequencies: list = field(default_factory=list)
    youngs_modulus: float = float("nan")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Waveforms:
    """Time series over one steady wingbeat, sampled uniformly.

    All arrays have shape (n,), in SI: time (s), thorax displacement x (m), wingtip deflection
    W(L) (m), muscle force (N), power F ẋ (W), aerodynamic force over both wings (N), and the
    kinetic, thorax potential and wing potential energies (J).
    """

    time: np.ndarray
    thorax_displacement: np.ndarray
    wingtip_deflection: np.ndarray
    muscle_force: np.ndarray
    power: np.ndarray
    aero_force: np.ndarray
    kinetic_energy: np.ndarray
    thorax_potential_energy: np.ndarray
    wing_potential_energy: np.ndarray


@functools.lru_cache(maxsize=None)
def _quantities(model) -> ca.Function:
    """Everything the metrics need at one point, from the state, force and parameters."""
    n = model.n_coordinates
    z = ca.SX.sym("z", model.n_states)
    force = ca.SX.sym("muscle_force")
    p = ca.SX.sym("p", len(model.parameter_names))
    q, v = z[:n], z[n:]
    a = model.ode(z, force, p)[n:]
    f = model.functions
    out = ca.vertcat(*f["energies"](q, v, p), *f["powers"](q, v, a, force, p),
                     f["aero_force"](q, v, p))
    return ca.Function("quantities", [z, force, p], [out])


@functools.lru_cache(maxsize=256)
def _batched(model, size: int) -> ca.Function:
    return _quantities(model).map(size)


QUANTITIES = ("kinetic", "thorax_pe", "wing_pe", "power", "drag_power", "truncation_power",
              "aero")


def _evaluate(orbit: Orbit, tau: np.ndarray) -> dict[str, np.ndarray]:
    """Every quantity at normalised times ``tau``."""
    model, params = orbit.model, orbit.params
    tau = np.atleast_1d(tau)
    z = orbit.evaluate(tau * orbit.period)
    force = orbit.force(tau * orbit.period)
    p = model.parameter_vector(params)
    values = np.array(_batched(model, tau.size)(z.T, force[None, :], p))
    out = dict(zip(QUANTITIES, values))
    n = model.n_coordinates
    out["x"] = z[:, 0]
    out["tip"] = z[:, 1:n] @ model.tip_deflection(params) if model.n_modes else \
        np.zeros(tau.size)
    out["force"] = force
    return out


def waveforms(orbit: Orbit, *, samples: int = 400) -> Waveforms:
    """The orbit's time series over one period, ``samples`` uniform times from t = 0."""
    tau = np.arange(samples) / samples
    e = _evaluate(orbit, tau)
    return Waveforms(tau * orbit.period, e["x"], e["tip"], e["force"], e["power"], e["aero"],
                     e["kinetic"], e["thorax_pe"], e["wing_pe"])


def _peak(values: np.ndarray) -> float:
    """Largest value of a periodic, uniformly sampled signal, refined by a parabola."""
    i = int(np.argmax(values))
    left, mid, right = values[i - 1], values[i], values[(i + 1) % values.size]
    curvature = left - 2 * mid + right
    if curvature >= 0:
        return float(mid)
    return float(mid - (right - left) ** 2 / (8 * curvature))


def _integrals(orbit: Orbit, dense: dict, keys_abs, keys_plain) -> dict[str, float]:
    """∫ over one period (s) by Gauss quadrature on each interval; for absolute values the
    intervals where the quantity changes sign are split at its roots, so the kinks of |·|
    are integrated exactly."""
    k, m = orbit.mesh.intervals, SAMPLES_PER_INTERVAL
    offset, dt = orbit.mesh.offset, orbit.period / k
    nodes = (GAUSS_NODES + 1) / 2
    gauss = _evaluate(orbit, offset + ((np.arange(k)[:, None] + nodes[None, :]) / k).ravel())
    out = {key: float(np.sum(gauss[key].reshape(k, -1) @ GAUSS_WEIGHTS) * dt / 2)
           for key in keys_plain}
    for key in keys_abs:
        per_interval = np.abs(gauss[key]).reshape(k, -1) @ GAUSS_WEIGHTS * dt / 2
        samples = dense[key].reshape(k, m)
        edges = np.concatenate([samples, np.roll(samples[:, 0], -1)[:, None]], axis=1)
        interval, j = np.nonzero(np.sign(edges[:, 1:]) * np.sign(edges[:, :-1]) < 0)
        if interval.size:
            roots = _roots(orbit, key, offset + (interval + j / m) / k,
                           offset + (interval + (j + 1) / m) / k,
                           edges[interval, j], edges[interval, j + 1])
            for i in np.unique(interval):
                start = offset + i / k
                bounds = np.concatenate([[start], np.sort(roots[interval == i]),
                                         [start + 1 / k]])
                lo, hi = bounds[:-1], bounds[1:]
                tau = (lo[:, None] + (hi - lo)[:, None] * nodes[None, :]).ravel()
                pieces = np.abs(_evaluate(orbit, tau)[key]).reshape(lo.size, -1)
                per_interval[i] = np.sum(pieces @ GAUSS_WEIGHTS * (hi - lo)) * orbit.period / 2
        out[key] = float(np.sum(per_interval))
    return out


def _roots(orbit: Orbit, key: str, lo, hi, g_lo, g_hi) -> np.ndarray:
    """Roots of ``key`` in the brackets [lo, hi] (normalised time), by the Illinois method,
    all brackets at once."""
    g_lo, g_hi = np.asarray(g_lo, float), np.asarray(g_hi, float)
    for _ in range(40):
        s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        g_s = _evaluate(orbit, s)[key]
        left = np.sign(g_s) == np.sign(g_lo)
        # Illinois: halve the end value that stays, so both ends keep moving
        hi, g_hi = np.where(left, hi, s), np.where(left, g_hi / 2, g_s)
        lo, g_lo = np.where(left, s, lo), np.where(left, g_s, g_lo / 2)
        if np.all((hi - lo) < 1e-12 / orbit.mesh.intervals):
            break
    return np.where(np.abs(g_lo) < np.abs(g_hi), lo, hi)


def _phase_lag(reference: np.ndarray, signal: np.ndarray) -> float:
    """Phase (rad, in [0, 2π)) by which ``signal``'s first harmonic lags ``reference``'s."""
    first = np.fft.rfft(signal)[1]
    ref = np.fft.rfft(reference)[1]
    return float(np.mod(np.angle(ref) - np.angle(first), 2 * np.pi))


def metrics(orbit: Orbit) -> Metrics:
    """The metrics of one steady wingbeat of ``orbit`` (SI units, see :data:`UNITS`)."""
    k, m = orbit.mesh.intervals, SAMPLES_PER_INTERVAL
    tau = orbit.mesh.offset + np.arange(k * m) / (k * m)
    d = _evaluate(orbit, tau)
    plain = _integrals(orbit, d, (), ("power", "drag_power", "truncation_power"))
    absolute = _integrals(orbit, d, ("power", "aero"), ())
    period = orbit.period
    potential = d["thorax_pe"] + d["wing_pe"]
    net = plain["power"] + plain["drag_power"] + plain["truncation_power"]
    model, params = orbit.model, orbit.params
    return Metrics(
        thorax_amplitude=(_peak(d["x"]) + _peak(-d["x"])) / 2,
        wingtip_amplitude=(_peak(d["tip"]) + _peak(-d["tip"])) / 2,
        energy_input=absolute["power"],
        peak_power=_peak(d["power"]),
        mean_power=plain["power"] / period,
        peak_aero_force=max(_peak(d["aero"]), _peak(-d["aero"])),
        mean_rectified_aero_force=absolute["aero"] / period,
        potential_energy_max=_peak(potential),
        potential_energy_min=-_peak(-potential),
        thorax_potential_energy_max=_peak(d["thorax_pe"]),
        wing_potential_energy_max=_peak(d["wing_pe"]),
        kinetic_energy_max=_peak(d["kinetic"]),
        dissipated_energy=-plain["drag_power"],
        energy_balance_residual=abs(net) / absolute["power"],
        thorax_phase_lag=_phase_lag(d["force"], d["x"]),
        wingtip_phase_lag=_phase_lag(d["x"], d["tip"]) if model.n_modes else float("nan"),
        natural_frequencies=[float(f) for f in model.natural_frequencies(params)],
        youngs_modulus=model.youngs_modulus(params),
    )
