"""Canonical channel names and their SI units, shared by simulation, sensors, logs and estimation.

Axes: body axes at the c.g. (x forward, y right wing, z down); angles and rates positive by the
right-hand rule (p roll right, q pitch up, r yaw right); α, β aerodynamic angles of the air-relative
velocity; ax, ay, az are specific force (what an accelerometer at the c.g. measures), body axes.
Surfaces: deflections in rad; elevator positive trailing edge down. The sign conventions of aileron and
rudder are stated by the simulation layer (``toolkit.simulate``) and written in each record's metadata.
"""

from __future__ import annotations

CHANNELS: dict[str, tuple[str, str]] = {
    "V": ("m/s", "true airspeed"),
    "alpha": ("rad", "angle of attack"),
    "beta": ("rad", "angle of sideslip"),
    "p": ("rad/s", "roll rate, body axes"),
    "q": ("rad/s", "pitch rate, body axes"),
    "r": ("rad/s", "yaw rate, body axes"),
    "phi": ("rad", "bank angle"),
    "theta": ("rad", "pitch attitude"),
    "psi": ("rad", "heading"),
    "ax": ("m/s^2", "specific force along body x at the c.g."),
    "ay": ("m/s^2", "specific force along body y at the c.g."),
    "az": ("m/s^2", "specific force along body z at the c.g."),
    "pdot": ("rad/s^2", "roll acceleration"),
    "qdot": ("rad/s^2", "pitch acceleration"),
    "rdot": ("rad/s^2", "yaw acceleration"),
    "qbar": ("Pa", "dynamic pressure"),
    "h": ("m", "altitude above sea level"),
    "u": ("m/s", "body-axis velocity x (air-relative)"),
    "v": ("m/s", "body-axis velocity y (air-relative)"),
    "w": ("m/s", "body-axis velocity z (air-relative)"),
    "de": ("rad", "elevator deflection"),
    "da": ("rad", "aileron deflection"),
    "dr": ("rad", "rudder deflection"),
    "throttle": ("-", "throttle command, 0..1"),
    "thrust": ("N", "propulsive force along body x"),
    "alphadot": ("rad/s", "rate of change of angle of attack"),
    "betadot": ("rad/s", "rate of change of angle of sideslip"),
    "ug": ("m/s", "turbulence velocity, body x"),
    "vg": ("m/s", "turbulence velocity, body y"),
    "wg": ("m/s", "turbulence velocity, body z"),
    "pg": ("rad/s", "rotary turbulence (gust) roll rate, body axes (aerodynamic rate = p - pg)"),
    "qg": ("rad/s", "rotary turbulence (gust) pitch rate, body axes (aerodynamic rate = q - qg)"),
    "rg": ("rad/s", "rotary turbulence (gust) yaw rate, body axes (aerodynamic rate = r - rg)"),
}

# The channel of each control surface the study designs inputs for.
SURFACE_CHANNELS: dict[str, str] = {"elevator": "de", "aileron": "da", "rudder": "dr"}


def unit_of(name: str) -> str:
    """SI unit of a canonical channel (KeyError for names outside the table)."""
    return CHANNELS[name][0]
