"""flapsim: drive-train models of flapping-wing insects and insect-scale robots."""

from .model import Model, model
from .parameters import ParameterError, Parameters, hawkmoth

__all__ = ["Model", "ParameterError", "Parameters", "hawkmoth", "model"]
