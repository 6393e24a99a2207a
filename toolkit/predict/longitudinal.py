"""Longitudinal handbook methods: lift slopes, downwash, tail dynamic pressure, drag build-up, pitching moment,
pitch-rate, α̇ and elevator derivatives. SI inside; every function states its source and validity.

Sources (the books were not all at hand when this was written; each citation names the section whose
method is implemented, and docs/prediction.md lists which were checked):
- USAF Stability and Control DATCOM (Hoak et al., 1978 rev.), sections 4.1.3.2, 4.3.1.2, 4.4.1, 7.1.1.1.
- J. Roskam, *Airplane Design* Part VI (1990), ch. 8 and 10.
- R. C. Nelson, *Flight Stability and Automatic Control*, 2nd ed. (1998), ch. 2–3.
- D. P. Raymer, *Aircraft Design: A Conceptual Approach*, 5th ed. (2012), §12.5 (drag build-up).
- H. Glauert, *The Elements of Aerofoil and Airscrew Theory*, 2nd ed. (1947), ch. 8 (thin-airfoil flap).
- H. Lamb, *Hydrodynamics*, 6th ed. (1932), §373 (apparent-mass factors of a prolate spheroid).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.predict import charts


def lift_slope_helmbold(aspect_ratio: float, sweep_half_chord: float, mach: float, cl_alpha_section: float) -> float:
    """Lift-curve slope of a straight-tapered lifting surface, per rad.

    DATCOM 4.1.3.2 eq. 4.1.3.2-a (Helmbold–Polhamus): CLα = 2πA / (2 + √(A²β²/κ² (1 + tan²Λ_c/2 / β²) + 4)),
    β = √(1 − M²), κ = clα / (2π). Valid subsonic (M < ~0.8 for thin sections), any aspect ratio.
    """
    beta = math.sqrt(1.0 - mach**2)
    kappa = cl_alpha_section / (2.0 * math.pi)
    A = aspect_ratio
    root = math.sqrt((A * beta / kappa) ** 2 * (1.0 + math.tan(sweep_half_chord) ** 2 / beta**2) + 4.0)
    return 2.0 * math.pi * A / (2.0 + root)


def wing_body_factor(body_diameter: float, span: float) -> float:
    """Wing-body lift factor K_wb = 1 + 0.025 (d/b) − 0.25 (d/b)² (Roskam Part VI §8.1.3.2, eq. 8.22; after
    DATCOM 4.3.1.2). Valid for d/b ≲ 0.3 and a wing of moderate sweep on a body of round-ish section."""
    r = body_diameter / span
    return 1.0 + 0.025 * r - 0.25 * r**2


def downwash_gradient(aspect_ratio: float, taper: float, sweep_quarter: float, h_tail: float, l_tail: float,
                      span: float) -> float:
    """dε/dα at the horizontal tail, low speed: 4.44 [K_A K_λ K_H √cos Λ_c/4]^1.19.

    DATCOM 4.4.1 eq. 4.4.1-a (Roskam Part VI eq. 8.45): K_A = 1/A − 1/(1 + A^1.7), K_λ = (10 − 3λ)/7,
    K_H = (1 − |h_H/b|) / (2 l_H / b)^(1/3); h_H tail height above the wing root chord plane, l_H from the
    wing MAC c/4 to the tail MAC c/4. Valid for straight-tapered wings, tail outside the wing wake core.
    """
    KA = 1.0 / aspect_ratio - 1.0 / (1.0 + aspect_ratio**1.7)
    Kl = (10.0 - 3.0 * taper) / 7.0
    KH = (1.0 - abs(h_tail / span)) / (2.0 * l_tail / span) ** (1.0 / 3.0)
    return 4.44 * (KA * Kl * KH * math.sqrt(math.cos(sweep_quarter))) ** 1.19


def tail_dynamic_pressure_ratio(cd0_wing: float, x_behind_te: float, z_from_wake: float, cbar: float) -> float:
    """η_h = q_h/q from the wing wake (DATCOM 4.4.1, eqs. 4.4.1-e..g; Perkins & Hage, ch. 5; propwash ignored).

    Wake centre-line loss Δq/q = 2.42 √CD0 / (x/c̄ + 0.3); wake half-width ζ/c̄ = 0.68 √(CD0 (x/c̄ + 0.15));
    Δq/q = (Δq/q)_0 cos²(π z / 2ζ) for |z| < ζ, else 0. Valid for x/c̄ > 0.5 behind the trailing edge.
    """
    xc = max(x_behind_te / cbar, 0.5)
    dq0 = 2.42 * math.sqrt(cd0_wing) / (xc + 0.3)
    zeta = 0.68 * math.sqrt(cd0_wing * (xc + 0.15)) * cbar
    z = abs(z_from_wake)
    return 1.0 - (dq0 * math.cos(math.pi * z / (2.0 * zeta)) ** 2 if z < zeta else 0.0)


def flap_effectiveness(chord_frac: float, viscous_factor: float) -> float:
    """τ = dα_0/dδ of a plain flap: thin-airfoil theory τ = 1 − (θ_f − sin θ_f)/π, cos θ_f = 2 c_f/c − 1
    (Glauert 1947 ch. 8; the theory curve of Nelson Fig. 2.21 / DATCOM 6.1.1.1), times an empirical
    viscous/gap factor given in the geometry file. Small deflections. See :func:`flap_effectiveness_datcom`
    for the handbook method that replaces the fixed factor."""
    theta_f = math.acos(2.0 * chord_frac - 1.0)
    return viscous_factor * (1.0 - (theta_f - math.sin(theta_f)) / math.pi)


def section_lift_slope_theory(t_c: float) -> float:
    """Potential-flow section lift slope with thickness, per rad: 2π (1 + 0.77 t/c) (Joukowski section,
    t/c = 3√3/4 ε; e.g. Abbott & von Doenhoff, *Theory of Wing Sections*, 1959, §4.3; the "(c_lα)_theory" that
    normalises the DATCOM 6.1.1.1 flap correction chart). Valid for t/c ≲ 0.2."""
    return 2.0 * math.pi * (1.0 + 0.77 * t_c)


def flap_effectiveness_datcom(chord_frac: float, t_c: float, cl_alpha_section: float) -> float:
    """τ = c_lδ / c_lα of a plain, sealed flap at small deflection by USAF DATCOM 6.1.1.1 (Roskam Part VI §8.1.2.1,
    Figs. 8.14 and 8.15): c_lδ = [c_lδ/(c_lδ)_theory](c_f/c, c_lα/(c_lα)_theory) · (c_lδ)_theory(c_f/c, t/c), both
    from digitised charts (``data/flap_lift_effectiveness_*.csv``, sources in the files); c_lα/(c_lα)_theory from
    :func:`section_lift_slope_theory`. Chart ranges: c_f/c 0.05–0.5, t/c 0–0.15, c_lα/(c_lα)_theory 0.7–1.0 (end
    values held outside, e.g. a 60 % flap is read at 50 %). The non-linear factor K′ is 1 at small deflection."""
    ratio = min(max(cl_alpha_section / section_lift_slope_theory(t_c), 0.7), 1.0)
    cf = min(max(chord_frac, 0.0), 0.5)
    theory = charts.family("flap_lift_effectiveness_theory", t_c, cf)
    corr = charts.family("flap_lift_effectiveness_correction", ratio, cf)
    if chord_frac < 0.05:  # below the charts: scale the 5 % value to zero at zero flap chord
        theory *= chord_frac / 0.05
    return corr * theory / cl_alpha_section


def control_effectiveness(chord_frac: float, t_c: float, cl_alpha_section: float, factor: float) -> float:
    """τ of a control surface: the DATCOM charts (:func:`flap_effectiveness_datcom`) unless the geometry file gives
    ``[controls] effectiveness_factor`` (finite ``factor``), which then multiplies the thin-airfoil τ."""
    if math.isfinite(factor):
        return flap_effectiveness(chord_frac, factor)
    return flap_effectiveness_datcom(chord_frac, t_c, cl_alpha_section)


def skin_friction(reynolds: float, mach: float, laminar_fraction: float) -> float:
    """Flat-plate skin friction: turbulent 0.455 / ((log10 Re)^2.58 (1 + 0.144 M²)^0.65), laminar 1.328/√Re,
    mixed by wetted fraction (Raymer 5th ed. eqs. 12.26–12.27). Valid Re 1e5–1e9."""
    turb = 0.455 / (math.log10(reynolds) ** 2.58 * (1.0 + 0.144 * mach**2) ** 0.65)
    lam = 1.328 / math.sqrt(reynolds)
    return laminar_fraction * lam + (1.0 - laminar_fraction) * turb


def form_factor_surface(t_c: float, x_tmax: float, mach: float, sweep_tmax: float) -> float:
    """Wing/tail form factor [1 + 0.6 (t/c)/(x/c)_m + 100 (t/c)^4][1.34 M^0.18 cos^0.28 Λ_m] (Raymer eq. 12.30).
    The Mach factor is taken as 1 below M 0.3 (it is a fit for M ≥ 0.3 and would vanish at M → 0)."""
    mach_term = 1.34 * mach**0.18 * math.cos(sweep_tmax) ** 0.28 if mach >= 0.3 else math.cos(sweep_tmax) ** 0.28
    return (1.0 + 0.6 / x_tmax * t_c + 100.0 * t_c**4) * mach_term


def form_factor_body(fineness: float) -> float:
    """Fuselage form factor 1 + 60/f³ + f/400, f = l/d (Raymer eq. 12.31). Valid f ≳ 2."""
    return 1.0 + 60.0 / fineness**3 + fineness / 400.0


def wetted_area_surface(exposed_area: float, t_c: float) -> float:
    """S_wet = S_exp (1.977 + 0.52 t/c) for t/c > 0.05, else 2.003 S_exp (Raymer eq. 7.9–7.10)."""
    return exposed_area * (1.977 + 0.52 * t_c if t_c > 0.05 else 2.003)


def apparent_mass_factors(fineness: float) -> tuple[float, float]:
    """(k1, k2) of a prolate spheroid of fineness ratio f, axial and transverse (Lamb §373; Munk 1924):
    e = √(1 − 1/f²), a0 = 2(1−e²)/e³ (½ ln((1+e)/(1−e)) − e), b0 = 1/e² − (1−e²)/(2e³) ln((1+e)/(1−e)),
    k1 = a0/(2 − a0), k2 = b0/(2 − b0). k2 − k1 is the factor of Nelson eq. 2.45 / DATCOM 4.2.2.1."""
    e = math.sqrt(1.0 - 1.0 / fineness**2)
    lg = math.log((1.0 + e) / (1.0 - e))
    a0 = 2.0 * (1.0 - e**2) / e**3 * (0.5 * lg - e)
    b0 = 1.0 / e**2 - (1.0 - e**2) / (2.0 * e**3) * lg
    return a0 / (2.0 - a0), b0 / (2.0 - b0)


def upwash_factor_ahead(distance: float, span: float, wing_area: float, cl_alpha_wing: float) -> float:
    """d(α + ε_u)/dα on the centre line a distance ``distance`` ahead of the wing's bound vortex, from a
    horseshoe vortex of span πb/4 (elliptic-loading equivalent) — the lifting-line theory behind Multhopp's
    upwash chart (Nelson Fig. 2.14; DATCOM 4.3.2.2). Valid for distance ≥ c/4 (ahead of the leading edge)."""
    bp = math.pi * span / 4.0
    s = bp / 2.0
    d = max(distance, 1e-6)
    g = wing_area * cl_alpha_wing / (2.0 * bp)  # Γ / (V α)
    r = math.sqrt(s * s + d * d)
    w = g / (4.0 * math.pi) * (2.0 * s / (d * r) - (2.0 / s) * (1.0 - d / r))
    return 1.0 + w


def cm_alpha_fuselage_multhopp(x: np.ndarray, width: np.ndarray, factor: np.ndarray, S: float, cbar: float) -> float:
    """Fuselage Cmα by Multhopp's strip method, per rad: (π / (2 S c̄)) ∫ w_f² d(α+ε_u)/dα dx
    (Nelson 2nd ed. eq. 2.46, which is per degree with 1/36.5; 57.3/36.5 = π/2). Valid for slender bodies."""
    return float(math.pi / (2.0 * S * cbar) * np.trapezoid(width**2 * factor, x))


def cm0_fuselage_munk(x: np.ndarray, width: np.ndarray, k2_minus_k1: float, alpha0_body: float | np.ndarray,
                      S: float, cbar: float) -> float:
    """Fuselage Cm0 (Munk), per rad form of Nelson eq. 2.45: (k2 − k1) π/(2 S c̄) ∫ w_f² (α0_w + i_f) dx, with
    α0_w the wing zero-lift angle relative to the fuselage reference line and i_f = 0 (straight camber line)."""
    return float(k2_minus_k1 * math.pi / (2.0 * S * cbar) * np.trapezoid(width**2 * alpha0_body, x))


def cm_ac_wing(cm0_section: float, aspect_ratio: float, sweep_quarter: float) -> float:
    """Wing Cm about its a.c. from the section value: cm0 A cos²Λ / (A + 2 cos Λ) (DATCOM 4.1.4.1 eq. 4.1.4.1-a,
    low speed, no twist term). Valid for straight-tapered wings at low speed."""
    c = math.cos(sweep_quarter)
    return cm0_section * aspect_ratio * c * c / (aspect_ratio + 2.0 * c)


def clq_wing(cl_alpha_wing: float, x_ac_minus_cg_over_c: float) -> float:
    """Wing CLq = (½ + 2 x̄/c̄) CLα_w, x̄ from the c.g. to the wing a.c., positive aft (DATCOM 7.1.1.1,
    eq. 7.1.1.1-a at low speed). Valid subsonic, moderate sweep."""
    return (0.5 + 2.0 * x_ac_minus_cg_over_c) * cl_alpha_wing


def tail_rate_terms(eta: float, vh: float, cla_h: float, l_h_over_c: float, deps: float) -> dict[str, float]:
    """Horizontal-tail contributions (Nelson 2nd ed. §3.4, the tail contributions to CLq, Cmq, CLα̇, Cmα̇; Roskam Part VI
    §10.2.6–10.2.7): CLq = 2 η V_H CLα_h; Cmq = −2.2 η V_H CLα_h l_h/c̄ (the factor 1.1 for the wing-body,
    Nelson); CLα̇ = 2 η V_H CLα_h dε/dα; Cmα̇ = −2 η V_H CLα_h (l_h/c̄) dε/dα. Quasi-steady, low speed."""
    return {
        "CLq": 2.0 * eta * vh * cla_h,
        "Cmq": -2.2 * eta * vh * cla_h * l_h_over_c,
        "CLadot": 2.0 * eta * vh * cla_h * deps,
        "Cmadot": -2.0 * eta * vh * cla_h * l_h_over_c * deps,
    }
