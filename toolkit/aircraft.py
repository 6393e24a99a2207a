"""Find an aircraft by name: our own JSBSim model under ``aircraft_models/<name>/`` or a stock JSBSim model.

An aircraft folder holds ``simulation.toml`` (how the simulator drives the model: JSBSim model name, whether it
is a stock model, integration rate, surface command map, trim settings), optionally the JSBSim XML
``<name>.xml`` (own models), ``geometry.toml`` (prediction) and ``servos.toml``. A name without a folder is
taken as a stock JSBSim model driven through the c172p-style normalised command map (see
``DEFAULT_STOCK_SETTINGS``). No JSBSim import here: the simulator resolves stock models itself.
"""

from __future__ import annotations

import copy
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from toolkit.errors import InputError, SpecError, ToolkitWarning
from toolkit.paths import aircraft_dir

# Command map of the stock JSBSim light aircraft (c172p, c182, pa28, J3Cub): normalised commands summed with
# the trim commands, then a zero-centred aerosurface_scale to radians (jsbsim.md section 2).
DEFAULT_STOCK_SETTINGS: dict[str, Any] = {
    # mixtures tried in order (trim adjusts the throttle only): 0.87 trims the c172p at 3000 ft, the pa28's governed
    # propeller needs 1.0, leaner mixtures trim at altitude (jsbsim.md section 1)
    "jsbsim": {"stock": True, "rate_hz": 120.0, "mixture": [0.87, 1.0, 0.7, 0.5], "gravity_model": 0},
    "surfaces": {
        "elevator": {"channel": "de", "position": "fcs/elevator-pos-rad", "command": "fcs/elevator-cmd-norm",
                     "kind": "norm", "sum_with": ["fcs/pitch-trim-cmd-norm"]},
        "aileron": {"channel": "da", "position": "fcs/left-aileron-pos-rad", "command": "fcs/aileron-cmd-norm",
                    "kind": "norm", "sum_with": ["fcs/roll-trim-cmd-norm"]},
        "rudder": {"channel": "dr", "position": "fcs/rudder-pos-rad", "command": "fcs/rudder-cmd-norm",
                   "kind": "norm", "sum_with": ["fcs/yaw-trim-cmd-norm"]},
    },
    "throttle": {"command": "fcs/throttle-cmd-norm", "position": "fcs/throttle-pos-norm"},
    "parameters": {},
}


@dataclass(frozen=True)
class Aircraft:
    """An aircraft the toolkit can fly: ``name`` and where its files are."""

    name: str
    folder: Path | None  # aircraft_models/<name>, None for a stock model without a folder
    stock: bool  # True: JSBSim's bundled model of that name; False: our own XML in ``folder``
    model: str  # JSBSim model name (file stem)
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def geometry_path(self) -> Path | None:
        if self.folder is None:
            return None
        p = self.folder / "geometry.toml"
        return p if p.is_file() else None

    @property
    def xml_path(self) -> Path | None:
        if self.stock or self.folder is None:
            return None
        return self.folder / f"{self.model}.xml"

    @property
    def rate_hz(self) -> float:
        return float(self.settings["jsbsim"]["rate_hz"])


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def load_settings(path: Path) -> dict[str, Any]:
    """Read a ``simulation.toml``; errors name the file."""
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: {exc}") from exc
    if "jsbsim" not in data:
        raise SpecError(f"{path}: missing table [jsbsim]")
    return data


def find_aircraft(name: str) -> Aircraft:
    """Our own model ``aircraft_models/<name>/`` (with ``simulation.toml``), a folder given by its path (any
    folder with a ``simulation.toml``; its name is then the path), or a stock JSBSim model by name.

    An own model is loaded from its folder's ``<model>.xml`` and nowhere else; a folder whose ``simulation.toml``
    says ``stock = true`` must not hold a ``<model>.xml`` of its own (which of the two would fly is then unclear).
    """
    if not name:
        raise InputError("aircraft name is empty")
    as_path = Path(name).expanduser()
    if ("/" in name or "\\" in name) and as_path.is_dir():
        folder = as_path.resolve()
        name = str(folder)
        if not (folder / "simulation.toml").is_file():
            raise InputError(f"aircraft folder {folder} has no simulation.toml")
    elif "/" in name or "\\" in name or name.startswith("."):
        raise InputError(f"aircraft '{name}' is neither a plain model name nor an existing folder")
    else:
        folder = aircraft_dir(name)
    sim_toml = folder / "simulation.toml"
    if sim_toml.is_file():
        data = load_settings(sim_toml)
        stock = bool(data["jsbsim"].get("stock", False))
        settings = _merge(DEFAULT_STOCK_SETTINGS, data) if stock else data
        settings["jsbsim"].setdefault("rate_hz", 120.0)
        model = str(settings["jsbsim"].get("model", name))
        own_xml = folder / f"{model}.xml"
        if stock and own_xml.is_file():
            raise InputError(f"{sim_toml}: stock = true loads JSBSim's bundled model '{model}', but this folder holds "
                             f"its own {own_xml}; set stock = false to fly that file, or remove it")
        if not stock and not own_xml.is_file():
            others = sorted(p.name for p in folder.glob("*.xml"))
            hint = f" (the folder has {', '.join(others)}: set model = \"{Path(others[0]).stem}\")" if others else ""
            raise InputError(f"{sim_toml}: model = \"{model}\" but {own_xml} does not exist; an aircraft folder "
                             f"flies its own XML only{hint}")
        return Aircraft(name, folder, stock, model, settings)
    return Aircraft(name, folder if folder.is_dir() else None, True, name, copy.deepcopy(DEFAULT_STOCK_SETTINGS))


# geometry.toml and the JSBSim XML must agree on the reference geometry: the values are copied from one to the
# other (trainer: to rounding; c172p: the XML's own); 1 % allows a rounded copy and catches a wrong one
GEOMETRY_REL = 0.01


def check_geometry_file(ac: Aircraft, xml: Path, area_ft2: float, span_ft: float, chord_ft: float) -> None:
    """Warn (``ToolkitWarning``) when the aircraft's ``geometry.toml`` and the loaded XML differ by more than
    ``GEOMETRY_REL`` on reference area, span or chord (the prediction uses the one, the simulator the other)."""
    path = ac.geometry_path
    if path is None:
        return
    try:
        with path.open("rb") as fh:
            ref = tomllib.load(fh).get("reference", {})
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SpecError(f"{path}: {exc}") from exc
    for key, xml_value, tag in (("area_ft2", area_ft2, "wingarea"), ("span_ft", span_ft, "wingspan"),
                                ("chord_ft", chord_ft, "chord")):
        if key not in ref:
            continue
        value = float(ref[key])
        if abs(value - xml_value) > GEOMETRY_REL * abs(xml_value):
            warnings.warn(f"{path}: [reference] {key} = {value:g} but {xml} <{tag}> gives {xml_value:g} "
                          f"(more than {GEOMETRY_REL:.0%} apart): prediction and simulation describe different "
                          f"aircraft", ToolkitWarning, stacklevel=2)
