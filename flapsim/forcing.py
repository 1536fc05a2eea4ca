"""The muscle force driving the thorax."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .parameters import Parameters


@dataclass(frozen=True)
class SineForce:
    """``F(t) = amplitude · sin(2π · frequency · t)``, the paper's muscle force.

    Parameters
    ----------
    amplitude : float
        F0 (N).
    frequency : float
        f (Hz); the period of the steady state is 1/f.
    """

    amplitude: float
    frequency: float

    @classmethod
    def from_parameters(cls, params: Parameters) -> SineForce:
        """The muscle force of ``params``.

        Parameters
        ----------
        params : Parameters
            Its ``force_amplitude`` (N) and ``frequency`` (Hz) are used.

        Returns
        -------
        SineForce
            ``F(t) = force_amplitude · sin(2π · frequency · t)`` (N).
        """
        return cls(params.force_amplitude, params.frequency)

    @property
    def period(self) -> float:
        """1/f (s)."""
        return 1.0 / self.frequency

    def __call__(self, t):
        """The force (N) at time(s) ``t`` (s); numpy arrays and CasADi symbols alike."""
        if isinstance(t, (ca.SX, ca.MX, ca.DM)):
            return self.amplitude * ca.sin(2 * np.pi * self.frequency * t)
        return self.amplitude * np.sin(2 * np.pi * self.frequency * np.asarray(t))
