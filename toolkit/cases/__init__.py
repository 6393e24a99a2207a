"""Case files: the TOML description of one estimation (data files, derived channels, model, start values,
maneuvers) read into a ``Case``, and the runs on it. Above the numeric core (``toolkit.estimation``), which
imports nothing from here.

- ``load_case(path) -> Case`` (``case``), the data formats (``reader``), derived channels (``expressions``)
- ``estimate(case, method)``, ``start_from_equation_error(case)``, ``split_case(case, at_s)``,
  ``validation_values(case, result)`` (``run``)
"""

from toolkit.cases.case import METHODS, Case, load_case
from toolkit.cases.run import estimate, split_case, start_from_equation_error, validation_values

__all__ = ["METHODS", "Case", "estimate", "load_case", "split_case", "start_from_equation_error", "validation_values"]
