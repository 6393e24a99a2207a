"""Estimation core: equation error, output error, filter error (nonlinear and linear), Cramér-Rao bounds.

Public API (see docs/estimation.md):

- ``Model``, ``pack``, ``unpack``, ``linear_model`` — model definition
- ``Maneuver``, ``maneuver_from_timehistory``, ``Parameter``, ``Problem``, ``build_problem`` — data and the
  parameter vector
- ``equation_error``, ``output_error``, ``filter_error``, ``filter_error_linear`` with ``EEMOptions``,
  ``OEMOptions``, ``FEMOptions`` — the estimators, each returning an ``EstimationResult``
- ``cramer_rao`` — information matrix and CRB along a noise-free response
- ``with_input_rule`` — the rule for the inputs between samples ("linear", the textbook's, or "cubic";
  ``toolkit.estimation.input_rule``)
- ``with_priors`` — a priori values and σ on a problem (a priori weighting); ``toolkit.estimation.validation``
  — proof of match, residual analysis, modes, signs (docs/validation.md)
"""

from toolkit.estimation.crb import cramer_rao, input_maneuver
from toolkit.estimation.eem import EEMOptions, equation_error
from toolkit.estimation.fem import FEMOptions, filter_error
from toolkit.estimation.fem_linear import filter_error_linear
from toolkit.estimation.linear import linear_model
from toolkit.estimation.model import Model, pack, unpack
from toolkit.estimation.oem import OEMOptions, output_error
from toolkit.estimation.problem import (
    Maneuver,
    Parameter,
    Problem,
    build_problem,
    maneuver_from_timehistory,
    priors_from,
    with_input_rule,
    with_priors,
)
from toolkit.estimation.result import EstimationResult

__all__ = [
    "EEMOptions", "EstimationResult", "FEMOptions", "Maneuver", "Model", "OEMOptions", "Parameter",
    "Problem", "build_problem", "cramer_rao", "equation_error", "filter_error",
    "filter_error_linear", "input_maneuver", "linear_model", "maneuver_from_timehistory",
    "output_error", "pack",
    "priors_from", "unpack", "with_input_rule", "with_priors",
]
