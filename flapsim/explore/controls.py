"""The explorer's sliders: which parameters have one, and each one's unit, range and step.

A slider's name, SI unit and description are the parameter's own
(:data:`flapsim.parameters.UNITS`, :data:`~flapsim.parameters.DESCRIPTIONS`) and it reads in
the parameter's display unit (:func:`flapsim.units.display`: mm, mg, mN …).  Its range spans
from ``1/SPAN`` to ``SPAN`` times the value the explorer starts from (the hawkmoth's, or a
``--params`` file's), in steps of a round size (1, 2 or 5 times a power of ten): the largest
that makes at least :data:`STEPS` of them (so fewer than 2.5 times as many), with the starting
value on a step.  The parameters without a slider (the model
extensions, the taper, Young's modulus, the hinge) are set by name in the page's
``NAME=VALUE`` box, as ``--set`` does.
"""

from __future__ import annotations

import dataclasses
import math

from ..parameters import DESCRIPTIONS, UNITS, Parameters, check_parameters
from ..units import display

__all__ = ["Control", "SLIDERS", "SPAN", "STEPS", "control", "controls"]

#: The parameters with a slider, in the page's order: the drive, the thorax and
#: transmission, then the wing and the air (the paper's Table 1).
SLIDERS = ("frequency", "force_amplitude", "thorax_stiffness", "thorax_mass",
           "transmission_ratio", "wing_frequency", "wing_mass", "wing_length", "wing_width",
           "wing_thickness", "drag_coefficient", "fluid_density")
#: A slider spans from 1/SPAN to SPAN times its starting value.
SPAN = 3.0
#: At least about this many steps from one end of a slider to the other (ends on a step).
STEPS = 400


@dataclasses.dataclass(frozen=True)
class Control:
    """One parameter's slider, in its display unit.

    Attributes
    ----------
    name : str
        The parameter.
    unit : str
        Its SI unit (:data:`flapsim.parameters.UNITS`).
    label : str
        The display unit the slider reads in.
    factor : float
        Display value per SI value.
    start, low, high, step : float
        The starting value, the ends and the step (display unit).
    description : str
        What the parameter is (:data:`flapsim.parameters.DESCRIPTIONS`).
    """

    name: str
    unit: str
    label: str
    factor: float
    start: float
    low: float
    high: float
    step: float
    description: str

    @property
    def title(self) -> str:
        """The slider's title: the name and the display unit, ``thorax stiffness (N/m)``."""
        words = self.name.replace("_", " ")
        return f"{words} ({self.label})" if self.label else words

    @property
    def decimals(self) -> int:
        """Decimals of the step (0 for a step of 1 or more)."""
        return max(0, -math.floor(math.log10(self.step) + 1e-9))

    @property
    def format(self) -> str:
        """The slider's number format (Numbro's, as Bokeh takes it): the step's decimals."""
        return "0." + "0" * self.decimals if self.decimals else "0"

    def to_si(self, value: float) -> float:
        """A slider value (display unit) in SI.

        Parameters
        ----------
        value : float
            In :attr:`label`.

        Returns
        -------
        float
            In :attr:`unit`.
        """
        return float(value) / self.factor


def _round_step(size: float) -> float:
    """The largest of 1, 2, 5 times a power of ten not above ``size`` (> 0)."""
    power = 10.0 ** math.floor(math.log10(size))
    return max(m * power for m in (1, 2, 5) if m * power <= size * (1 + 1e-12))


def control(name: str, value: float) -> Control:
    """The slider of parameter ``name`` starting at ``value``.

    Parameters
    ----------
    name : str
        A parameter with a slider (:data:`SLIDERS`).
    value : float
        Its starting value (SI, > 0).

    Returns
    -------
    Control
    """
    if name not in SLIDERS:
        raise ValueError(f"{name!r} has no slider: expected one of {', '.join(SLIDERS)}")
    unit = UNITS[name]
    label, factor = display(unit)
    label = "" if unit == "1" else label
    start = value * factor
    step = _round_step(start * (SPAN - 1 / SPAN) / STEPS)
    digits = max(0, -math.floor(math.log10(step))) + 3  # clean the float noise of k * step

    def on_grid(k: int) -> float:
        return round(start + k * step, digits)

    low = on_grid(-math.floor((start - start / SPAN) / step))
    high = on_grid(math.floor((start * SPAN - start) / step))
    return Control(name, unit, label, factor, round(start, digits), low, high, step,
                   DESCRIPTIONS[name])


def controls(params: Parameters) -> list[Control]:
    """Every slider (:data:`SLIDERS`), starting at ``params``' values.

    Parameters
    ----------
    params : Parameters
        The starting values (SI).

    Returns
    -------
    list of Control
    """
    check_parameters(params)
    return [control(name, getattr(params, name)) for name in SLIDERS]
