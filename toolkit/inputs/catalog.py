"""One entry point for every designer: ``design_input(kind, ...)`` (used by the CLI and the comparisons)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from toolkit import limits
from toolkit.errors import InputError
from toolkit.inputs.design import Constraints, InputDesign
from toolkit.inputs.multisine import multisine
from toolkit.inputs.multistep import SHAPES, classic, multistep
from toolkit.inputs.sweeps import sweep

KINDS = ("doublet", "3211", "m3211", "211", "pulse", "multistep", "sweep", "schroeder", "multisine")


def design_input(
    kind: str, *, amplitude: float, dt: float, surfaces: Sequence[str] = ("de",), omega_n: float | None = None,
    step_s: float | None = None, band_hz: tuple[float, float] | None = None, sequence: Sequence[float] | None = None,
    duration_s: float | None = None, sweep_kind: str = "log", fade_s: float = 0.0, phases: str | None = None,
    cycles: int = 1, seed: int | None = None, constraints: Constraints | None = None, name: str | None = None,
    harmonics: Mapping[str, Sequence[int]] | None = None,
) -> InputDesign:
    """Build a design by kind.

    Multisteps (doublet, 3211, m3211, 211, pulse, multistep) take their step width from ``step_s``, from
    ``omega_n`` [rad/s] by the ω_n·Δt rule, or from the centre of ``band_hz``; ``sequence`` gives the steps of a
    general multistep. Sweeps and multisines need ``band_hz`` and ``duration_s`` (the sweep length or the
    multisine period). ``surfaces`` lists the excited surfaces (several only for multisines).
    """
    if kind not in KINDS:
        raise InputError(f"unknown input kind '{kind}' (known: {', '.join(KINDS)})")
    c = constraints or Constraints()
    _check_size(kind, dt, duration_s, step_s, band_hz, cycles, len(surfaces), c)
    if kind in SHAPES or kind == "multistep":
        if len(surfaces) != 1:
            raise InputError(f"a {kind} excites one surface, got {', '.join(surfaces)}")
        if kind == "multistep":
            if not sequence:
                raise InputError("multistep needs a step sequence (e.g. 3,2,1,1 as 1,1,1,-1,-1,1,-1)")
            from toolkit.inputs.multistep import step_width

            w = step_width("multistep", omega_n, step_s, band_hz)
            return multistep(sequence, w, amplitude, dt, surfaces[0], c, name=name)
        return classic(kind, amplitude, dt, surfaces[0], omega_n, step_s, band_hz, c, name)
    if band_hz is None or duration_s is None:
        raise InputError(f"a {kind} needs a band (f_min, f_max in Hz) and a duration_s")
    if kind == "sweep":
        if len(surfaces) != 1:
            raise InputError(f"a sweep excites one surface, got {', '.join(surfaces)}")
        return sweep(band_hz[0], band_hz[1], duration_s, amplitude, dt, surfaces[0], sweep_kind, fade_s, c, name)
    rule = phases or ("schroeder" if kind == "schroeder" else "optimized")
    return multisine(list(surfaces), band_hz[0], band_hz[1], duration_s, amplitude, dt, phases=rule, cycles=cycles,
                     seed=seed, constraints=c, name=name, harmonics=harmonics)


MAX_STEP_S = 60.0  # one multistep step: a minute is far beyond any mode's period (phugoid ~ 30 s)


def _check_size(kind: str, dt: float, duration_s: float | None, step_s: float | None,
                band_hz: tuple[float, float] | None, cycles: int, n_surfaces: int, c: Constraints) -> None:
    """Rates, durations and the record's size against toolkit.limits, before any array is made (a multisine
    also holds a samples x harmonics table: its harmonics are the multiples of 1/duration_s up to f_max)."""
    rate = limits.rate(1.0 / limits.positive(dt, "dt (1 / --rate-hz)", "s"), "rate_hz (--rate-hz)")
    if duration_s is not None:
        limits.duration(duration_s, "duration_s (--duration-s)")
    if step_s is not None:
        limits.duration(step_s, "step_s (--step-s)", MAX_STEP_S)
    if not isinstance(cycles, int) or cycles < 1:
        raise InputError(f"cycles (--cycles) {cycles!r}: must be a whole number >= 1")
    total = (duration_s or 0.0) * cycles + c.quiet_before_s + c.quiet_after_s
    limits.duration(total, "the whole input (duration_s x cycles + quiet times)")
    columns = n_surfaces + 1
    if kind in ("schroeder", "multisine") and band_hz is not None and duration_s is not None:
        columns += math.ceil(limits.finite(band_hz[1], "band_hz (--band-hz) f_max", "Hz") * duration_s)
    limits.record_memory(total * rate, columns, "--duration-s/--rate-hz/--band-hz", "the input")


def design_from_mapping(spec: Mapping[str, Any], dt: float, where: str = "design") -> InputDesign:
    """A design from a TOML-like table: {kind, amplitude_deg | amplitude_rad, omega_n, band_hz, ...}."""
    from toolkit.units import DEG

    d = dict(spec)
    kind = d.pop("kind", None)
    if kind is None:
        raise InputError(f"{where}: missing 'kind'")
    if "amplitude_deg" in d:
        amp = float(d.pop("amplitude_deg")) * DEG
    elif "amplitude_rad" in d:
        amp = float(d.pop("amplitude_rad"))
    else:
        raise InputError(f"{where}: give amplitude_deg or amplitude_rad")
    cons: dict[str, Any] = {k: d.pop(k) for k in ("quiet_before_s", "quiet_after_s", "peak_rad", "rate_rad_s", "energy")
            if k in d}
    if "max_duration_s" in d:
        cons["duration_s"] = d.pop("max_duration_s")
    name = d.pop("name", None)
    if "band_hz" in d:
        d["band_hz"] = tuple(float(x) for x in d["band_hz"])
    if "surfaces" in d:
        d["surfaces"] = tuple(d["surfaces"])
    allowed = {"surfaces", "omega_n", "step_s", "band_hz", "sequence", "duration_s", "sweep_kind", "fade_s",
               "phases", "cycles", "seed", "harmonics"}
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise InputError(f"{where}: unknown key(s) {', '.join(unknown)}")
    try:
        return design_input(kind, amplitude=amp, dt=dt, constraints=Constraints(**cons), name=name, **d)
    except TypeError as exc:
        raise InputError(f"{where}: {exc}") from exc
