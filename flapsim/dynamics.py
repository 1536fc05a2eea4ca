"""The generated equations of motion, loaded and bound to parameters.

A :class:`Model` is one formulation with a number of wing modes.  It fills the generated
functions' parameter vector from :class:`~flapsim.parameters.Parameters` and the wing's modes,
so a parameter sweep never re-derives anything.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import importlib
import math
import numbers
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np
import scipy.linalg

from .compiled import Batched
from .options import DEFAULT_FORMULATION, MAX_MODES, check_formulation
from .parameters import (UNITS, ParameterError, ParameterTypeError, Parameters, check_integer,
                         check_parameters, farthest_from_default, format_value)
from .wing import WingModes, beam_for_mass, tune_youngs_modulus, wing_modes

__all__ = ["BODY_HASH_PREFIX", "Model", "QUANTITIES", "StaleGeneratedCodeError", "load_generated",
           "model", "wing_for"]

PLACEHOLDER_MODULUS = 1e10  # Pa; only its ratio to the tuned value matters
#: What :attr:`Model.quantities` returns, in order: the kinetic energy, the potential energy
#: of the thorax and of both wings (J), the muscle, drag, thorax damping and truncation powers
#: (W), and the aerodynamic force on both wings (N).
QUANTITIES = ("kinetic", "thorax_pe", "wing_pe", "power", "drag_power", "damping_power",
              "truncation_power", "aero")


class StaleGeneratedCodeError(RuntimeError):
    """The generated code was derived from other sources than the current ``derive/``, or
    edited by hand since."""


#: How a generated module's line holding the hash of its body begins.
BODY_HASH_PREFIX = "# body sha256:"


def load_generated(formulation: str, n_modes: int, hinge: bool = False):
    """Import ``generated/<formulation>_modes<N>.py`` (``..._hinge.py`` with the hinge),
    checking it is current.

    Parameters
    ----------
    formulation : {"paper", "exact"}
        The formulation (see :func:`model`).
    n_modes : int
        Wing modes kept, 0 (rigid wings) to :data:`flapsim.options.MAX_MODES`.
    hinge : bool
        The series-elastic hinge's equations (the wing root angle a coordinate).

    Returns
    -------
    module
        The generated module: ``build()``, ``PARAMETERS``, ``COEFFICIENTS``, … (SI units).

    Raises
    ------
    StaleGeneratedCodeError
        If the module was derived from other sources than the current ``derive/``, or its
        body (everything after the header comments) no longer has the sha256 its header
        records: it was edited by hand.
    """
    from .derive import derivation_hash  # imports no SymPy

    check_formulation(formulation, n_modes)
    name = f"{formulation}_modes{n_modes}{'_hinge' if hinge else ''}"
    module = importlib.import_module(f"flapsim.generated.{name}")
    _check_body(module, f"generated/{name}.py")
    current = derivation_hash()
    if module.DERIVATION_HASH != current:
        raise StaleGeneratedCodeError(
            f"generated/{name}.py was derived from other sources "
            f"(hash {module.DERIVATION_HASH[:12]}) than the current derive/ "
            f"({current[:12]}): run `make derive`")
    return module


def _check_body(module, name: str) -> None:
    """The module's source after its header comments hashes to what the header records."""
    lines = Path(module.__file__).read_text(encoding="utf-8").splitlines(keepends=True)
    count = 0
    while count < len(lines) and lines[count].startswith("#"):
        count += 1
    recorded = [line[len(BODY_HASH_PREFIX):].strip() for line in lines[:count]
                if line.startswith(BODY_HASH_PREFIX)]
    body = "".join(lines[count:])
    if recorded != [hashlib.sha256(body.encode("utf-8")).hexdigest()]:
        raise StaleGeneratedCodeError(
            f"{name} was edited by hand (its body does not match the sha256 in its header"
            f"{'' if recorded else ', which has none'}): edit derive/ instead and run "
            f"`make derive` (python -m flapsim.derive) to regenerate it")


@functools.lru_cache(maxsize=64)
def _wing(wing_mass, wing_length, wing_width, wing_thickness, planform, wing_frequency,
          youngs_modulus, n_modes, n_elements) -> WingModes:
    # the rectangle as constants, so it is the paper's wing to the last bit
    width, thickness = (wing_width, wing_thickness) if planform is None else \
        planform.profiles(wing_length, wing_width, wing_thickness)
    beam = beam_for_mass(length=wing_length, width=width, thickness=thickness,
                         mass=wing_mass, youngs_modulus=youngs_modulus or PLACEHOLDER_MODULUS)
    if youngs_modulus is None:
        beam = tune_youngs_modulus(beam, first_frequency=wing_frequency, n_elements=n_elements)
    # rigid wings still need the spanwise integrals of y; one mode costs nothing
    return wing_modes(beam, n_modes=max(n_modes, 1), n_elements=n_elements)


# the Parameters fields (numbers) the wing is built from, besides wing_planform
_WING_INPUTS = ("wing_mass", "wing_length", "wing_width", "wing_thickness", "wing_taper_ratio",
                "wing_thickness_taper_ratio", "wing_frequency", "youngs_modulus")
# what building the wing from validated inputs raises when they are beyond what float
# arithmetic represents: ParameterError from flapsim.wing, LinAlgError, an overflow, or a
# verification of the tuned modulus that misses
_BREAKDOWN = (ValueError, ArithmeticError, RuntimeError)


def _wing_inputs(params: Parameters) -> tuple:
    """_wing's arguments: the planform (taper or table; None for the rectangle) and the rest."""
    return (params.wing_mass, params.wing_length, params.wing_width, params.wing_thickness,
            params.planform, params.wing_frequency, params.youngs_modulus)


def wing_for(params: Parameters, *, n_modes: int, n_elements: int = 100) -> WingModes:
    """The wing's modes for ``params`` (cached): a beam of uniform density with the chord and
    thickness of :attr:`Parameters.planform <flapsim.parameters.Parameters.planform>`
    (constant for the paper's rectangle), E tuned to ``wing_frequency`` unless
    ``youngs_modulus`` is given.

    Parameters
    ----------
    params : Parameters
        The wing's fields are used: ``wing_mass`` (kg), ``wing_length``, ``wing_width`` (the
        mean chord), ``wing_thickness`` (m, the mean), the taper ratios or ``wing_planform``,
        ``wing_frequency`` (Hz) and ``youngs_modulus`` (Pa or None).
    n_modes : int
        Modes to compute, 0 to ``2 * n_elements``; at least one is computed, even for 0
        (rigid wings still need the spanwise integrals).
    n_elements : int
        Hermite beam elements of the wing model, >= 1.

    Returns
    -------
    WingModes
        Mass-normalised clamped-free modes (SI units).

    Raises
    ------
    ParameterError
        If ``n_modes`` or ``n_elements`` is out of range, or the wing's finite-element model
        overflows or underflows with these inputs: the message names the wing input farthest
        from its default (in log scale) and the range of it that works with the others.
    TypeError
        If ``params`` is not :class:`~flapsim.parameters.Parameters`, or a count is not an
        integer.
    """
    check_parameters(params)
    n_elements = check_integer(n_elements, "n_elements", 1)
    n_modes = check_integer(n_modes, "n_modes", 0, 2 * n_elements)
    computed = max(n_modes, 1)  # rigid wings share the one-mode wing's cache entry
    try:
        return _wing(*_wing_inputs(params), computed, n_elements)
    except _BREAKDOWN as error:
        raise _wing_error(params, error, lambda p: _wing.__wrapped__(
            *_wing_inputs(p), computed, n_elements)) from None


@functools.cache
def _hawkmoth_modulus() -> float:
    """The Young's modulus (Pa) tuned for the default wing: youngs_modulus's reference."""
    return float(_wing(*_wing_inputs(Parameters()), 1, 100).beam.youngs_modulus)


def _wing_error(params: Parameters, error: Exception, build) -> ParameterError:
    """The ParameterError for a wing that ``build(params)`` cannot represent in floats.

    It names the wing input farthest from its default in log scale, and the range of it
    (powers of ten times the default) for which ``build`` works with the other inputs kept.
    """
    tuned = params.youngs_modulus is None
    names = [n for n in _WING_INPUTS if n != ("youngs_modulus" if tuned else "wing_frequency")]
    reference = {**Parameters().to_dict(), "youngs_modulus": _hawkmoth_modulus()}
    name = farthest_from_default(params, names, defaults=reference)
    value, default = getattr(params, name), reference[name]
    under = "underflow" in str(error)
    over = "overflow" in str(error).replace("underflow", "")
    cause = "underflows" if under and not over else "overflows" if over and not under else \
        "overflows or underflows"

    def works(power: int) -> bool:
        try:
            build(params.replace(**{name: default * 10.0**power}))
        except _BREAKDOWN:
            return False
        return True

    def edge(good: int, bad: int) -> int:
        """The last power that works, between a working and a failing one (bisection)."""
        while abs(bad - good) > 1:
            middle = (good + bad) // 2
            good, bad = (middle, bad) if works(middle) else (good, middle)
        return good

    # the float range, with a margin: 1e-300 to 1e+300
    lowest, highest = (math.ceil(-300 - math.log10(default)),
                       math.floor(300 - math.log10(default)))
    offset = math.log10(value) - math.log10(default)
    bad = math.ceil(offset) if offset > 0 else math.floor(offset)
    unit = UNITS[name]
    label = "the hawkmoth's tuned value" if name == "youngs_modulus" else "its default"
    reference = f"{label}, {default:.4g} {unit}"
    if not works(0):
        accepted = f" nearer {reference}, but other wing inputs are far from theirs too"
    elif works(bad):
        accepted = f" nearer {reference}"
    else:
        low = edge(0, bad) if offset < 0 else (None if works(lowest) else edge(0, lowest))
        high = edge(0, bad) if offset > 0 else (None if works(highest) else edge(0, highest))
        low, high = (None if j is None else f"{default * 10.0**j:.3g}" for j in (low, high))
        bounds = f"from about {low} to {high}" if low and high else \
            f"up to about {high}" if high else f"from about {low} up"
        accepted = f", {bounds} with the other wing inputs as given ({reference})"
    return ParameterError(
        f"{name} = {format_value(value)} is out of range: the wing's finite-element model "
        f"{cause} with it; expected a finite number > 0 ({unit}){accepted}")


@dataclass(frozen=True, eq=False)
class Model:
    """Equations of motion ``M(q) q̈ = f(q, q̇, F)`` of one formulation and mode count.

    Use :func:`model` to get one.  The state is ``z = (q, q̇)`` with ``q = (x, q_1, …)``:
    the thorax displacement x (m) and the modal coordinates q_k (m kg^½); with the
    series-elastic hinge ``q = (x, θ, q_1, …)``, θ the wing root angle (rad).  Index the
    state through :attr:`rotation_index`, :attr:`modal_slice` and :attr:`kink_index`.

    Attributes
    ----------
    generated : module
        The generated code the equations come from (:func:`load_generated`).
    formulation : str
        ``"paper"`` or ``"exact"`` (see ``docs/paper-errata.md``).
    n_modes : int
        Wing modes kept; 0 means rigid wings.
    n_elements : int
        Finite elements of the wing model.
    hinge : bool
        With the series-elastic hinge (``hinge_stiffness``, ``hinge_damping``).
    """

    formulation: str
    n_modes: int
    n_elements: int
    generated: object
    hinge: bool = False

    @property
    def n_coordinates(self) -> int:
        """Number of generalised coordinates, ``n_modes + 1`` (x and the q_k), one more with
        the hinge (θ)."""
        return self.n_modes + 1 + self.hinge

    @property
    def rotation_index(self) -> int | None:
        """Where the wing root angle θ (rad) sits in ``q`` (1, after x), None without the
        hinge (θ is then x/Γ); its rate is at ``n_coordinates + rotation_index`` in z."""
        return 1 if self.hinge else None

    @property
    def modal_slice(self) -> slice:
        """Where the modal coordinates q_k (m kg^½) sit in ``q`` (and, shifted by
        ``n_coordinates``, their rates in z)."""
        first = 1 + self.hinge
        return slice(first, first + self.n_modes)

    @property
    def kink_index(self) -> int:
        """The entry of z whose sign changes are the drag's kinks (``|θ̇|``): the thorax velocity
        ẋ (θ̇ = ẋ/Γ), or θ̇ with the hinge; the mesh puts a point on each reversal of it."""
        return self.n_coordinates + (1 if self.hinge else 0)

    def rotation(self, z: np.ndarray, params: Parameters) -> tuple[np.ndarray, np.ndarray]:
        """The wing root angle θ (rad) and its rate θ̇ (rad/s) from states ``z`` (..., n_states).

        Parameters
        ----------
        z : ndarray
            States in SI, the last axis ``n_states`` long.
        params : Parameters
            ``transmission_ratio`` (m/rad) is used without the hinge.
        """
        n = self.n_coordinates
        if self.hinge:
            return z[..., 1], z[..., n + 1]
        return z[..., 0] / params.transmission_ratio, z[..., n] / params.transmission_ratio

    @property
    def n_states(self) -> int:
        """Length of the state ``z = (q, q̇)``, ``2 · n_coordinates``."""
        return 2 * self.n_coordinates

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the entries of the generated functions' parameter vector ``p``, in order."""
        return self.generated.PARAMETERS

    @functools.cached_property
    def functions(self) -> dict[str, ca.Function]:
        """The generated CasADi functions ``dynamics``, ``energies``, ``powers`` and
        ``aero_force``, by name (SI units; see the generated module's docstring)."""
        return self.generated.build()

    @functools.cached_property
    def quantities(self):
        """Everything the metrics and the energy balance need at one time, batched and
        compiled (:class:`flapsim.compiled.Batched`): ``quantities(z, muscle_force, p)``
        gives one row per column of the :data:`QUANTITIES` in SI (J, W, N)."""
        n = self.n_coordinates
        z = ca.SX.sym("z", self.n_states)
        force = ca.SX.sym("muscle_force")
        p = ca.SX.sym("p", len(self.parameter_names))
        q, v = z[:n], z[n:]
        a = self.ode(z, force, p)[n:]
        f = self.functions
        out = ca.vertcat(*f["energies"](q, v, p), *f["powers"](q, v, a, force, p),
                         f["aero_force"](q, v, p))
        return Batched(ca.Function("quantities", [z, force, p], [out]))

    @functools.cached_property
    def ode(self) -> ca.Function:
        """``ż = ode(z, F, p)`` in SI (s⁻¹ times the state's units); the solve is CasADi's.

        The mass matrix is equilibrated first, ``D M D (D⁻¹ q̈) = D Q`` with
        ``D = diag(M)^-½``: its entries mix units (kg for x, kg m² for the hinge's θ, 1 for
        a mass-normalised mode), and with the hinge θ's ~1e-7 kg m² beside the modes' 1
        makes M's condition number ~4e10, which CasADi's symbolic QR (Gram–Schmidt) turned
        into relative errors of 1e-5 in q̈ and an energy balance that no mesh closes.
        Equilibrated, the condition number is that of the physics (~6e3 at most).
        """
        n = self.n_coordinates
        z = ca.SX.sym("z", 2 * n)
        force = ca.SX.sym("muscle_force")
        p = ca.SX.sym("p", len(self.parameter_names))
        mass_matrix, forcing = self.functions["dynamics"](z[:n], z[n:], force, p)
        equilibrate = 1 / ca.sqrt(ca.diag(mass_matrix))  # the diagonal is positive
        scaled = ca.diag(equilibrate) @ mass_matrix @ ca.diag(equilibrate)
        rate = ca.vertcat(z[n:], equilibrate * ca.solve(scaled, equilibrate * forcing))
        return ca.Function("ode", [z, force, p], [rate], ["z", "muscle_force", "p"], ["rate"])

    def wing(self, params: Parameters) -> WingModes:
        """The wing's modes for ``params``.

        Parameters
        ----------
        params : Parameters
            The wing's fields are used (see :func:`wing_for`).

        Raises
        ------
        ParameterError
            If the wing's finite-element model overflows (see :func:`wing_for`).
        TypeError
            If ``params`` is not :class:`~flapsim.parameters.Parameters`.
        """
        return wing_for(params, n_modes=self.n_modes, n_elements=self.n_elements)

    def parameter_vector(self, params: Parameters) -> np.ndarray:
        """The generated functions' ``p`` for ``params``, in SI units (cached, read-only).

        The forcing (``force_amplitude``, ``frequency``) is not part of it: the muscle force
        is an input of the generated functions.  So every point of a frequency sweep shares
        one vector, unless ``thorax_loss_factor`` is set: its equivalent viscous damping
        ``η k / (2π f)`` (:attr:`Parameters.thorax_damping_total
        <flapsim.parameters.Parameters.thorax_damping_total>`) follows the drive frequency.

        Parameters
        ----------
        params : Parameters
            The system's parameters (SI units).

        Returns
        -------
        ndarray
            Shape (len(parameter_names),), ordered as :attr:`parameter_names`.

        Raises
        ------
        ParameterError
            If the wing's model or its spanwise integrals overflow with these parameters: the
            message names the wing input to change and the range that works.
        TypeError
            If ``params`` is not :class:`~flapsim.parameters.Parameters` (a dict, say).
        """
        check_parameters(params)
        key = tuple(getattr(params, name) for name in _NOT_FORCING)
        if params.thorax_loss_factor:  # its equivalent viscous damping depends on f
            key += (params.frequency,)
        vector = self._vectors.get(key)
        if vector is None:
            if len(self._vectors) > 4096:
                self._vectors.clear()
            vector = self._vectors[key] = self._fill(params)
        return vector

    @functools.cached_property
    def _vectors(self) -> dict:
        return {}

    def _fill(self, params: Parameters) -> np.ndarray:
        if not self.hinge and params.hinge_stiffness is not None:
            raise ParameterError(
                f"hinge_stiffness = {format_value(params.hinge_stiffness)} needs the hinge's "
                f"model (flapsim.model(..., hinge=True)); this one has the static "
                f"transmission: expected hinge_stiffness = None or inf with it")
        if self.hinge and params.hinge_stiffness is None:
            raise ParameterError("hinge_stiffness = None (the static transmission) with the "
                                 "hinge's model: expected a finite number > 0 (N m/rad), or "
                                 "flapsim.model(..., hinge=False)")
        if not self.hinge and params.hinge_damping:
            raise ParameterError(
                f"hinge_damping = {format_value(params.hinge_damping)} needs a hinge: "
                f"expected 0 with the static transmission, or give hinge_stiffness")
        wing = self.wing(params)
        try:
            vector = self._values(params, wing)
        except _BREAKDOWN as error:
            raise _wing_error(params, error, lambda p: self._values(p, _wing.__wrapped__(
                *_wing_inputs(p), self.n_modes, self.n_elements))) from None
        vector.setflags(write=False)
        return vector

    def _values(self, params: Parameters, wing: WingModes) -> np.ndarray:
        """The entries of ``p``; FloatingPointError if a spanwise integral over/underflows."""
        weights = {}
        values = []
        with np.errstate(over="raise", under="raise", divide="raise", invalid="raise"):
            for name in self.parameter_names:
                if name in self.generated.COEFFICIENTS:
                    values.append(self._coefficient(wing, name, weights))
                elif name.startswith("omega"):
                    values.append(wing.frequencies[int(name[5:]) - 1])
                elif name == "thorax_damping_total":  # viscous + the loss factor's equivalent
                    values.append(params.thorax_damping_total)

                else:
                    values.append(getattr(params, name))
        vector = np.array(values, dtype=float)
        if not np.all(np.isfinite(vector)):
            raise FloatingPointError("overflow in a spanwise integral of the wing")
        return vector

    def _coefficient(self, wing: WingModes, name: str, cache: dict) -> float:
        measure, y_power, modes, node = self.generated.COEFFICIENTS[name]
        if measure in ("mass", "area"):
            return wing.integral(y_power=y_power, modes=modes, measure=measure)
        if "quadrature" not in cache:
            cache["quadrature"] = wing.quadrature(self.generated.ASSUMPTIONS["n_quadrature"])
        nodes, weights, shapes = cache["quadrature"]
        if measure == "node_y":
            return nodes[node]
        if measure == "node_weight":
            return weights[node]
        return shapes[modes[0], node]

    def tip_deflection(self, params: Parameters) -> np.ndarray:
        """``φ_k(L)`` (kg^-½): the wingtip deflection W(L) per modal coordinate.

        Parameters
        ----------
        params : Parameters
            The wing's fields are used (see :func:`wing_for`).

        Returns
        -------
        ndarray
            Shape (n_modes,), in kg^-½ (W(L) in m is ``Σ_k φ_k(L) q_k``, q_k in m kg^½).
        """
        check_parameters(params)
        return np.asarray(self.wing(params).tip_deflection_per_modal_coordinate())[:self.n_modes]

    def natural_frequencies(self, params: Parameters) -> np.ndarray:
        """Linear natural frequencies of the coupled system about rest (Hz), drag left out.

        Parameters
        ----------
        params : Parameters
            The system's parameters (SI units); the forcing is not used.

        Returns
        -------
        ndarray
            Shape (n_coordinates,), ascending, in Hz.
        """
        return _natural_frequencies(self, self.parameter_vector(params).tobytes()).copy()

    def _natural_frequencies(self, p: np.ndarray) -> np.ndarray:
        m, k = (np.array(a) for a in self.linearised(np.zeros(self.n_coordinates), p))
        eigenvalues = scipy.linalg.eigh(k, m, eigvals_only=True)
        return np.sqrt(np.clip(eigenvalues, 0, None)) / (2 * np.pi)

    @functools.cached_property
    def linearised(self) -> ca.Function:
        """``(M, K) = linearised(q, p)``: mass matrix and stiffness ``−∂f/∂q`` at rest
        velocity and zero force (kg and N/m in the coordinates' units)."""
        n = self.n_coordinates
        q = ca.SX.sym("q", n)
        p = ca.SX.sym("p", len(self.parameter_names))
        mass_matrix, forcing = self.functions["dynamics"](q, ca.DM.zeros(n), 0, p)
        return ca.Function("linearised", [q, p], [mass_matrix, -ca.jacobian(forcing, q)],
                           ["q", "p"], ["mass_matrix", "stiffness"])

    def youngs_modulus(self, params: Parameters) -> float:
        """Young's modulus of the wing used (Pa): tuned, or ``params.youngs_modulus``.

        Parameters
        ----------
        params : Parameters
            The wing's fields are used (see :func:`wing_for`).
        """
        return float(self.wing(params).beam.youngs_modulus)


# the Parameters fields p depends on: all but the forcing
_NOT_FORCING = tuple(f.name for f in dataclasses.fields(Parameters)
                     if f.name not in ("force_amplitude", "frequency"))


@functools.lru_cache(maxsize=4096)
def _natural_frequencies(model: Model, p: bytes) -> np.ndarray:
    # keyed by the parameter vector: a frequency sweep shares one (the force is an input)
    return model._natural_frequencies(np.frombuffer(p))


def model(n_modes: int = 1, formulation: str = DEFAULT_FORMULATION, *,
          n_elements: int = 100, hinge: bool = False) -> Model:
    """The wing–thorax model with ``n_modes`` wing modes (0: rigid wings).

    Parameters
    ----------
    n_modes : int
        Wing modes kept, 0 to 4.
    formulation : {"paper", "exact"}
        ``"paper"`` reproduces the published numbers (truncated inertia, linearised drag);
        ``"exact"`` keeps the whole kinetic energy and the drag ``−½ρC_D v|v|`` by quadrature.
    n_elements : int
        Hermite beam elements of the wing model, >= 1.
    hinge : bool
        The series-elastic hinge (README, "Model extensions"): θ is a coordinate, tied to
        x/Γ by ``hinge_stiffness`` and ``hinge_damping``, which must then be given.

    Returns
    -------
    Model
        One instance per argument set (cached).

    Raises
    ------
    ParameterError
        If ``n_modes`` or ``n_elements`` is out of range, or ``formulation`` is unknown.
    TypeError
        If ``n_modes`` or ``n_elements`` is not an integer (a bool or a float, say).
    """
    if isinstance(n_modes, bool) or not isinstance(n_modes, numbers.Integral):
        raise ParameterTypeError(f"n_modes = {format_value(n_modes)} is not an integer: "
                                 f"expected the number of wing modes, 0 (rigid) to {MAX_MODES}")
    n_elements = check_integer(n_elements, "n_elements", 1)
    try:
        check_formulation(formulation, n_modes)
    except ValueError as error:
        raise ParameterError(str(error)) from None
    if not isinstance(hinge, bool):
        raise ParameterTypeError(f"hinge = {format_value(hinge)} is not a bool: expected True "
                                 f"(the series-elastic hinge) or False")
    return _model(int(n_modes), formulation, n_elements, hinge)


@functools.lru_cache(maxsize=None)
def _model(n_modes: int, formulation: str, n_elements: int, hinge: bool = False) -> Model:
    return Model(formulation, n_modes, n_elements, load_generated(formulation, n_modes, hinge),
                 hinge)
