"""The input-design comparison of a study spec on its JSBSim aircraft: every model of the study is an axis.

``compare-inputs maneuvers/<aircraft>.toml`` on a study spec whose ``[compare]`` names no plant model (or that has
no ``[compare]``) flies, for each ``[[models]]`` entry (the trainer: ``longitudinal`` with ``lon_gust``,
``lateral`` with ``lat_gust``), the study's own aircraft, trim, turbulence, sensors and model structure
(``toolkit.design.study_plant``) with the default designs of that axis:

- ``3211`` and ``doublet``: multisteps on every surface of the model's estimation maneuvers, timed on each
  surface's predicted mode (ω_n Δt rules of ``toolkit.inputs``), flown in sequence on several surfaces
  (``toolkit.design.sequences``);
- ``multisine``: an orthogonal phase-optimised multisine over those surfaces (one per surface, interleaved
  harmonics), band ¼ of the slowest to 3× the fastest of the surfaces' modes (input_design.md §2: ω_min ≈ ½–⅓ of
  the mode, ω_max ≈ 2–3×), period STUDY_MULTISINE_PERIOD_S;
- ``spec``: the study's own estimation maneuvers for the model, as the study flies them.

The ``[compare]`` table may set: ``runs`` (default STUDY_COMPARE_RUNS per design), ``normalization``, ``seed``
(default the study's master seed), ``workers``, ``methods`` (default the model's), ``models`` (a subset),
``record_s`` (default: the longest design plus STUDY_FREE_RESPONSE_S), ``reference_peak_deg`` (default the
amplitude of the model's first estimation maneuver), ``reference_energy``, ``reference_output_peak_deg``,
``designs`` (for every axis) and ``[compare.plant]`` options of a study plant (``integration_hz``, ``start``,
...; shared by the axes). Primary parameters are the model's own.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from toolkit.design.compare import METHODS, CompareConfig, _design_key, _raw_design, config_from_mapping
from toolkit.design.plants import plant_from_mapping
from toolkit.errors import InputError
from toolkit.tomlfile import read_toml
from toolkit.units import DEG

STUDY_BAND = (0.25, 3.0)
STUDY_MULTISINE_PERIOD_S = 10.0
STUDY_FREE_RESPONSE_S = 3.0  # after the longest design: ≥ 2 periods of the slowest compared mode of the trainer
STUDY_COMPARE_RUNS = 100  # issue 20: 100 runs per design by default
REFERENCE_OUTPUT = {"elevator": "alpha", "aileron": "beta", "rudder": "beta"}  # equal_peak_output, per axis
_KEYS = {"plant", "designs", "normalization", "runs", "seed", "workers", "methods", "models", "record_s",
         "reference_peak_deg", "reference_energy", "reference_output_peak_deg", "dt_s"}


def default_designs(plant: Any) -> list[dict[str, Any]]:
    """3211, doublet, the orthogonal multisine and the spec's own maneuvers on the plant's surfaces."""
    f = [plant.mode_omega(ch) / (2 * math.pi) for ch in plant.input_names]
    band = [round(STUDY_BAND[0] * min(f), 3), round(STUDY_BAND[1] * max(f), 3)]
    return [{"name": "3211", "kind": "3211"}, {"name": "doublet", "kind": "doublet"},
            {"name": "multisine", "kind": "multisine", "band_hz": band, "duration_s": STUDY_MULTISINE_PERIOD_S},
            {"name": "spec", "kind": "study"}]


def configs_from_study(path: Path, table: Mapping[str, Any]) -> list[CompareConfig]:
    """One comparison per model of the study spec at ``path`` (see the module docstring)."""
    from toolkit.study.spec import load_study_spec

    where = f"{path} [compare]"
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(unknown)} for a study's comparison "
                         f"(allowed: {', '.join(sorted(_KEYS))})")
    spec = load_study_spec(path)
    over = dict(table.get("plant", {}))
    over.pop("type", None)
    names = [m.name for m in spec.models]
    chosen = list(table.get("models") or names)
    bad = [m for m in chosen if m not in names]
    if bad:
        raise InputError(f"{where}: models {bad} are not [[models]] of the study ({', '.join(names)})")
    dt = 1.0 / spec.sensor_rate_hz
    if "dt_s" in table and abs(float(table["dt_s"]) - dt) > 1e-12:
        raise InputError(f"{where}: dt_s = {table['dt_s']} must be the study's sensor interval {dt:g} s")
    out = []
    for mspec in (m for m in spec.models if m.name in chosen):
        first = next((spec.maneuver(n) for n in mspec.maneuvers if spec.maneuver(n).use == "estimation"), None)
        if first is None:
            raise InputError(f"{path}: model '{mspec.name}' has no estimation maneuver to compare designs on")
        plant_table = {"type": "study", "spec": str(Path(path).resolve()), **over, "model": mspec.name}
        try:
            plant = plant_from_mapping(plant_table, dt)
        except InputError as exc:
            raise InputError(f"{path} [compare.plant]: {exc}") from exc
        peak = table.get("reference_peak_deg")
        try:
            cfg = CompareConfig(
                plant=plant_table, designs=tuple(dict(d) for d in (table.get("designs") or default_designs(plant))),
                normalization=str(table.get("normalization", "equal_peak_input")),
                runs=int(table.get("runs", STUDY_COMPARE_RUNS)), seed=int(table.get("seed", spec.seed)), dt=dt,
                record_s=1.0, reference_peak_rad=first.amplitude_rad if peak is None else float(peak) * DEG,
                reference_energy=None if table.get("reference_energy") is None else float(table["reference_energy"]),
                reference_output=REFERENCE_OUTPUT[first.surface],
                reference_output_peak_rad=None if table.get("reference_output_peak_deg") is None
                else float(table["reference_output_peak_deg"]) * DEG,
                methods=tuple(table.get("methods", mspec.methods or METHODS)), primary=tuple(mspec.primary),
                workers=int(table.get("workers", 2)), source=f"{where} ({mspec.name} axis)")
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"{where}: {exc}") from exc
        record = table.get("record_s")
        if record is None:
            longest = max(_raw_design(_design_key(cfg, i)).duration_s for i in range(len(cfg.designs)))
            record = math.ceil(longest + STUDY_FREE_RESPONSE_S)
        out.append(cfg.with_(record_s=float(record)))
    return out


def load_configs(path: str | Path) -> list[CompareConfig]:
    """The comparisons of a TOML file, one per axis: its ``[compare]`` table with an explicit ``[compare.plant]``
    naming one plant (the numpy stand-in, or a study plant with its ``model``) is one comparison; a study spec
    (``[study]``) whose ``[compare]`` names no plant model, or that has no ``[compare]``, is compared on JSBSim for
    every one of its models (``toolkit.design.study_compare``)."""
    p = Path(path)
    data = read_toml(p)
    if "compare" not in data and "study" not in data:
        raise InputError(f"{p}: no [compare] table (the input-design comparison reads [compare]; see "
                         f"docs/inputs.md)")
    table = dict(data.get("compare", {}))
    plant = dict(table.get("plant", {}))
    if "study" in data and plant.get("type", "study") == "study" and "model" not in plant:
        return configs_from_study(p, table)
    if "compare" not in data:
        raise InputError(f"{p}: no [compare] table (the input-design comparison reads [compare]; see "
                         f"docs/inputs.md)")
    if plant.get("type") == "study" and "spec" not in plant and "study" in data:
        table["plant"] = {**plant, "spec": str(p.resolve())}  # the study file itself
    return [config_from_mapping(table, source=f"{p} [compare]")]


def load_config(path: str | Path) -> CompareConfig:
    """The first comparison of ``load_configs`` (a study's first model)."""
    return load_configs(path)[0]
