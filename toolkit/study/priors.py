"""A priori information of one model parameter ([models.priors] of a study spec; Jategaonkar 2015, Sect. 4.17)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

# Biases have no predicted value: a prior on them must be typed in.
NO_PREDICTION_PREFIXES = ("bx_", "by_")


@dataclass(frozen=True)
class PriorSpec:
    """A priori value and σ of one model parameter (a priori weighting, Jategaonkar 2015, Sect. 4.17).

    ``source`` "prediction": the DATCOM-style value at the trim point; "value": ``value`` as typed. σ is ``std``
    (the parameter's unit) or ``rel_std``·|value|.
    """

    name: str
    source: str
    value: float | None = None
    std: float | None = None
    rel_std: float | None = None

    def resolve(self, prediction: Mapping[str, float]) -> tuple[float, float] | None:
        """(value, σ) at this trim point; None when the prediction has no (finite, non-zero-σ) value for it."""
        v = self.value if self.source == "value" else prediction.get(self.name)
        if v is None or not math.isfinite(float(v)):
            return None
        s = self.std if self.std is not None else float(self.rel_std or 0.0) * abs(float(v))
        if not (math.isfinite(s) and s > 0.0):
            return None
        return float(v), float(s)

    def describe(self) -> str:
        sigma = f"σ {self.std:g}" if self.std is not None else f"σ {100.0 * float(self.rel_std or 0.0):g} %"
        return f"prediction, {sigma}" if self.source == "prediction" else f"{self.value:g}, {sigma}"
