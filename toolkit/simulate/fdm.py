"""JSBSim instance creation, silent logging, cached property nodes and the surface command map.

The only module family that imports ``jsbsim`` (with trim, run, truth and linear in this package).
Units: JSBSim properties are English (ft, lbf, slug); conversion to SI happens where values leave this package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import jsbsim

from toolkit.aircraft import Aircraft, find_aircraft
from toolkit.errors import InputError
from toolkit.paths import project_root


class _QuietLogger(jsbsim.FGLogger):
    """Keeps JSBSim's console chatter (trim iterations, loading banners) off the console.

    While ``capture`` is a list, messages are appended to it (used to name the failing trim axis).
    """

    def __init__(self) -> None:
        super().__init__()
        self.capture: list[str] | None = None

    def set_level(self, level: Any) -> None:
        if self.capture is not None:
            self.capture.append("\n")

    def file_location(self, filename: str, line: int) -> None:
        pass

    def message(self, message: str) -> None:
        if self.capture is not None:
            self.capture.append(message)

    def format(self, fmt: Any) -> None:
        pass

    def flush(self) -> None:
        pass


_LOGGER: _QuietLogger | None = None


def _quiet() -> _QuietLogger:
    global _LOGGER
    if _LOGGER is None:
        _LOGGER = _QuietLogger()
        jsbsim.set_logger(_LOGGER)
    return _LOGGER


class captured_log:  # noqa: N801 - used as a context manager
    """``with captured_log() as lines:`` collects JSBSim's log text emitted inside the block."""

    def __enter__(self) -> list[str]:
        self._logger = _quiet()
        self._logger.capture = []
        return self._logger.capture

    def __exit__(self, *exc: object) -> None:
        self._logger.capture = None


def jsbsim_version() -> str:
    return str(jsbsim.__version__)


def new_fdm(aircraft: Aircraft | str, rate_hz: float | None = None) -> jsbsim.FGFDMExec:
    """A fresh FDM with the aircraft loaded and the step set (default: the aircraft's rate)."""
    ac = find_aircraft(aircraft) if isinstance(aircraft, str) else aircraft
    _quiet()
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    rate = float(rate_hz if rate_hz is not None else ac.rate_hz)
    if not (rate > 0 and math.isfinite(rate)):
        raise InputError(f"integration rate must be positive, got {rate_hz}")
    # the step must be set before loading: FCS filters and actuators compute their coefficients at load time
    fdm.set_dt(1.0 / rate)
    root = jsbsim.get_default_root_dir()
    if ac.stock:
        ok = fdm.load_model(ac.model)
    else:
        ok = fdm.load_model_with_paths(
            ac.model, str(project_root() / "aircraft_models"), f"{root}/engine", f"{root}/systems"
        )
    if not ok:
        raise InputError(f"aircraft '{ac.name}': JSBSim could not load model '{ac.model}'")
    fdm.set_dt(1.0 / rate)
    gm = ac.settings["jsbsim"].get("gravity_model")
    if gm is not None:
        fdm["simulation/gravity-model"] = int(gm)
    return fdm


class Props:
    """Cached property nodes: ``props.get(path)`` / ``props.set(path, value)`` without string look-ups per step."""

    def __init__(self, fdm: jsbsim.FGFDMExec) -> None:
        self._pm = fdm.get_property_manager()
        self._nodes: dict[str, Any] = {}

    def node(self, path: str) -> Any:
        n = self._nodes.get(path)
        if n is None:
            if not self._pm.hasNode(path):
                raise InputError(f"JSBSim property '{path}' does not exist in this model")
            n = self._pm.get_node(path)
            self._nodes[path] = n
        return n

    def has(self, path: str) -> bool:
        return path in self._nodes or bool(self._pm.hasNode(path))

    def get(self, path: str) -> float:
        return float(self.node(path).get_double_value())

    def set(self, path: str, value: float) -> None:
        self.node(path).set_double_value(float(value))


@dataclass(frozen=True)
class Surface:
    """How a deflection [rad] becomes a JSBSim command for one control surface.

    ``kind = "rad"``: ``command`` is an external radian input added after the gain (our own models).
    ``kind = "norm"``: ``command`` is a normalised command summed with ``sum_with`` (the trim commands) and
    scaled by a zero-centred map: ``pos = n * gain_pos`` for n >= 0, ``n * gain_neg`` for n < 0 (probed).
    """

    name: str
    channel: str
    position: str
    command: str
    kind: str
    sum_with: tuple[str, ...]
    gain_pos: float  # rad per unit normalised command above zero ("norm" only)
    gain_neg: float  # rad per unit below zero
    min_rad: float
    max_rad: float

    def command_for(self, position_rad: float, others: float) -> float:
        """Command value that puts the surface at ``position_rad`` given the summed trim commands ``others``."""
        if self.kind == "rad":
            raise AssertionError("radian surfaces take the increment directly")
        n = position_rad / self.gain_pos if position_rad >= 0 else position_rad / self.gain_neg
        return n - others


def surface_map(fdm: jsbsim.FGFDMExec, aircraft: Aircraft) -> dict[str, Surface]:
    """Surfaces of the aircraft keyed by channel (de, da, dr); normalised maps are probed at ±1 via run_ic()."""
    props = Props(fdm)
    out: dict[str, Surface] = {}
    specs = aircraft.settings.get("surfaces", {})
    probe: dict[str, tuple[float, float]] = {}
    norm = {k: s for k, s in specs.items() if s.get("kind", "rad") == "norm"}
    if norm:
        saved = {p: props.get(p) for s in norm.values() for p in [s["command"], *s.get("sum_with", [])]}
        for p in saved:
            props.set(p, 0.0)
        for sign in (1.0, -1.0):
            for s in norm.values():
                props.set(s["command"], sign)
            fdm.run_ic()
            for k, s in norm.items():
                lo, hi = probe.get(k, (0.0, 0.0))
                v = props.get(s["position"])
                probe[k] = (lo, v) if sign > 0 else (v, hi)
        for p, v in saved.items():
            props.set(p, v)
        fdm.run_ic()
    for key, s in specs.items():
        kind = s.get("kind", "rad")
        if kind == "norm":
            lo, hi = probe[key]
            gp, gn = hi, -lo
            mn, mx = min(lo, hi), max(lo, hi)
            if gp <= 0 or gn <= 0:
                raise InputError(f"aircraft '{aircraft.name}': surface {key} map is not increasing ({lo}, {hi})")
        elif kind == "rad":
            gp = gn = 1.0
            mn = math.radians(float(s["min_deg"]))
            mx = math.radians(float(s["max_deg"]))
        else:
            raise InputError(f"aircraft '{aircraft.name}': surface {key} kind '{kind}' is not 'rad' or 'norm'")
        out[s["channel"]] = Surface(
            key, s["channel"], s["position"], s["command"], kind, tuple(s.get("sum_with", [])), gp, gn, mn, mx
        )
    return out


def apply_parameters(fdm: jsbsim.FGFDMExec, parameters: dict[str, float]) -> None:
    """Write model parameters (e.g. ``{"aero/param/Cmq": -12.0}``); names without '/' go under aero/param/."""
    props = Props(fdm)
    for name, value in parameters.items():
        path = name if "/" in name else f"aero/param/{name}"
        props.set(path, float(value))
