"""Options of the filter error (all three formulations): the textbook defaults of ``ml_fem2``.

Below every filter-error module (``fem_relaxation``, ``fem_exact``, ``fem_ekf``, ``fem_linear``) and the
dispatcher ``fem`` above them, so that none of them imports another only for its options.
"""

from __future__ import annotations

from dataclasses import dataclass

from toolkit.estimation import settings

FORMULATIONS = ("relaxation", "exact", "ekf")  # FEMOptions.formulation (its comment)


@dataclass(frozen=True)
class FEMOptions:
    """Textbook defaults of ``ml_fem2``."""

    max_iterations: int = 15
    tolerance: float = 1e-4  # relative change of det R
    step: float = 1e-4  # relative perturbation for forward-difference sensitivities
    max_halvings: int = 10
    r_update_from: int = 3  # R frozen until this iteration (iterFupR), then updated with F compensation
    riccati: str = "potter"  # "potter" | "care" (textbook K = P Cᵀ R⁻¹) | "discrete" (riccati.discrete_gain)
    linearisation_step: float = 1e-4
    initial_R_std: tuple[float, ...] | None = None  # None: initial R from a run with K = 0
    constrain_kc: bool = True
    # "relaxation": the textbook iteration only; "exact": then the exact likelihood with the measurement noise G
    # estimated and a full innovation covariance (``fem_exact``), started from the textbook result; "ekf": the same
    # likelihood along the time-varying extended Kalman filter instead of the constant gain (``fem_ekf``)
    formulation: str = "relaxation"

    def __post_init__(self) -> None:
        settings.validate(self)  # issue 23: types and ranges of the settings
