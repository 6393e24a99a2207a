"""Lateral-directional handbook methods: sideslip, roll-rate, yaw-rate, aileron and rudder derivatives.

Conventions: stability axes at the trim α unless stated; β positive wind from the right; p̂ = pb/2V,
r̂ = rb/2V; +δa gives a positive (right-wing-down) rolling moment (right aileron up); +δr is trailing edge
left (positive side force, negative yawing moment). Lengths l_v, z_v: vertical-tail a.c. behind and above
the c.g., body axes. Sources as in :mod:`toolkit.predict.longitudinal`, plus
B. Etkin & L. D. Reid, *Dynamics of Flight*, 3rd ed. (1996), §5.10–5.11 (strip theory of rate derivatives).
"""

from __future__ import annotations

import math

import numpy as np

from toolkit.predict import charts
from toolkit.predict.liftingline import Loading


def sidewash_factor(sv_over_s: float, sweep_quarter_wing: float, zw_over_depth: float, aspect_ratio: float) -> float:
    """η_v (1 + dσ/dβ) = 0.724 + 3.06 (S_v/S)/(1 + cos Λ_c/4) + 0.4 z_w/z_f + 0.009 A (USAF DATCOM 5.3.1.1;
    Roskam Part VI §10.2.4.1; Nelson 2nd ed. §2.5); z_w from the body centre line to the wing root c/4, positive
    DOWN (a high wing lowers the sidewash), z_f the fuselage depth there. Valid for conventional wing-body-tail
    configurations."""
    return 0.724 + 3.06 * sv_over_s / (1.0 + math.cos(sweep_quarter_wing)) + 0.4 * zw_over_depth + 0.009 * aspect_ratio


def vt_span_factor(fin_height: float, body_depth_at_fin: float) -> float:
    """Empirical factor k_v on the fin side force for the fuselage beneath it, vs b_v/2r_1, from the digitised chart
    ``data/vt_body_factor_kv.csv`` (Roskam Part VI §10.2.4.1 Fig. 10.12, after DATCOM 5.3.1.1; source in the file).
    Constant outside b_v/2r_1 0–6."""
    return charts.curve("vt_body_factor_kv", fin_height / body_depth_at_fin)


def wing_body_interference_ki(zw_over_half_depth: float) -> float:
    """K_i of the body side force, from ``data/wing_body_interference_ki.csv`` (Roskam Part VI §10.2.4.1, after
    DATCOM 5.2.1.1; vs z_w/(d/2), z_w positive DOWN from the centre line to the wing root; held beyond ±1)."""
    return charts.curve("wing_body_interference_ki", zw_over_half_depth)


def vt_effective_aspect_ratio(geometric_ar: float, taper: float, span_over_body_depth: float, xh_over_cv: float,
                              zh_over_span: float, sh_over_sv: float) -> float:
    """Effective aspect ratio of a vertical tail on a body with a horizontal tail (USAF DATCOM 5.3.1.1; Roskam
    Part VI §10.2.4.1): A_eff = (A_v(B)/A_v) A_v [1 + K_H (A_v(HB)/A_v(B) − 1)], with the three digitised charts
    ``vt_aspect_ratio_body`` (vs b_v/2r_1, taper 0.6 and 1.0, linear between, 0.6 curve below),
    ``vt_aspect_ratio_htail`` (vs z_H/b_v, curves x_H/c_v 0.5–0.8, end curves held) and ``vt_htail_size_factor_kh``
    (vs S_h/S_v, held beyond 2). A_v = b_v²/S_v of the exposed panel. Valid for a conventional single fin with the
    horizontal tail on the body or the fin."""
    body = charts.family("vt_aspect_ratio_body", min(max(taper, 0.6), 1.0), span_over_body_depth)
    htail = charts.family("vt_aspect_ratio_htail", xh_over_cv, min(max(zh_over_span, 0.0), 1.0))
    kh = charts.curve("vt_htail_size_factor_kh", sh_over_sv)
    return body * geometric_ar * (1.0 + kh * (htail - 1.0))


def body_s0(stations: np.ndarray, widths: np.ndarray, max_cross_section: float) -> float:
    """Body cross-section S_0 at x_0, where the flow ceases to be potential: x_0/l = 0.378 + 0.527 x_1/l, x_1 the
    station of the most negative dS/dx (DATCOM 4.2.1.1 / Roskam Part VI §10.2.4.1). S(x) is taken as
    S_max (w(x)/w_max)² from the planform width distribution (no depth distribution in the geometry file)."""
    x = np.linspace(stations[0], stations[-1], 1001)
    area = max_cross_section * (np.interp(x, stations, widths) / np.max(widths)) ** 2
    x1 = x[int(np.argmin(np.gradient(area, x)))]
    length = stations[-1] - stations[0]
    x0 = stations[0] + length * (0.378 + 0.527 * (x1 - stations[0]) / length)
    return float(max_cross_section * (np.interp(x0, stations, widths) / np.max(widths)) ** 2)


def cy_beta_body(ki: float, s0: float, S: float) -> float:
    """CYβ_B = −2 K_i S_0/S (Roskam Part VI eq. 10.28; DATCOM 5.2.1.1), S_0 the body cross-section at x_0
    (:func:`body_s0`). Slender-body theory with a viscous cut-off, per rad."""
    return -2.0 * ki * s0 / S


def cy_beta_wing_dihedral(dihedral: float) -> float:
    """CYβ_w = −0.0001 |Γ_deg| per degree of β, i.e. −0.00573 |Γ_deg| per rad (DATCOM 5.1.1.1; Roskam Part VI
    eq. 10.27). Γ in rad here."""
    return -0.00573 * abs(math.degrees(dihedral))


def cl_beta_wing_position(aspect_ratio: float, zw: float, body_diameter: float, span: float) -> float:
    """ΔClβ of the wing vertical position, per rad: 1.2 √A (z_w/b)(2D/b) with z_w positive DOWN from the body
    centre line to the wing root c/4 (DATCOM 5.2.2.1 eq. 5.2.2.1-b, there per degree with /57.3). High wing
    (z_w < 0) is stabilising. Valid for bodies of round-ish section, D the average fuselage diameter there."""
    return 1.2 * math.sqrt(aspect_ratio) * (zw / span) * (2.0 * body_diameter / span)


def cn_beta_body(volume: float, depth: float, width: float, S: float, b: float) -> float:
    """Fuselage Cnβ = −1.3 (Vol_f / (S b)) (D_f / W_f), per rad (Raymer 5th ed. eq. 16.47, after Munk's
    slender-body moment with an empirical viscous factor). Valid for conventional fuselages, l/d 4–10."""
    return -1.3 * volume / (S * b) * depth / width


def cn_beta_wing(CL: float, aspect_ratio: float) -> float:
    """Wing Cnβ = CL² / (4πA) for an unswept wing (DATCOM 5.1.3.1 eq. 5.1.3.1-a, Λ = 0), per rad."""
    return CL**2 / (4.0 * math.pi * aspect_ratio)


def vt_terms(cy_beta_v: float, l_v: float, z_v: float, b: float, alpha: float) -> dict[str, float]:
    """Vertical-tail contributions in stability axes at α, from the fin's sideslip derivative CYβ_v (< 0):
    the fin's local sideslip is β + p z_v/V − r l_v/V (body axes), giving (Roskam Part VI eqs. 10.36, 10.44,
    10.58, 10.64, 10.69, 10.74; Etkin & Reid §5.10) with l_s = l_v cos α + z_v sin α, z_s = z_v cos α − l_v sin α:
    Clβ = CYβ_v z_s/b, Cnβ = −CYβ_v l_s/b, CYp = 2 CYβ_v z_s/b, Clp = 2 CYβ_v (z_s/b)², Cnp = −2 CYβ_v l_s z_s/b²,
    CYr = −2 CYβ_v l_s/b, Clr = −2 CYβ_v l_s z_s/b², Cnr = 2 CYβ_v (l_s/b)²."""
    ls = l_v * math.cos(alpha) + z_v * math.sin(alpha)
    zs = z_v * math.cos(alpha) - l_v * math.sin(alpha)
    return {
        "CYbeta": cy_beta_v,
        "Clbeta": cy_beta_v * zs / b,
        "Cnbeta": -cy_beta_v * ls / b,
        "CYp": 2.0 * cy_beta_v * zs / b,
        "Clp": 2.0 * cy_beta_v * (zs / b) ** 2,
        "Cnp": -2.0 * cy_beta_v * ls * zs / b**2,
        "CYr": -2.0 * cy_beta_v * ls / b,
        "Clr": -2.0 * cy_beta_v * ls * zs / b**2,
        "Cnr": 2.0 * cy_beta_v * (ls / b) ** 2,
    }


def rudder_terms(cy_dr: float, l_v: float, z_v: float, b: float, alpha: float) -> dict[str, float]:
    """Rudder: CYδr = η_v (S_v/S) CLα_v τ_r K_b (input); Clδr = CYδr z_s/b, Cnδr = −CYδr l_s/b (Roskam Part VI
    §10.3.6; Nelson 2nd ed. §2.6), stability axes at α."""
    ls = l_v * math.cos(alpha) + z_v * math.sin(alpha)
    zs = z_v * math.cos(alpha) - l_v * math.sin(alpha)
    return {"CYdr": cy_dr, "Cldr": cy_dr * zs / b, "Cndr": -cy_dr * ls / b}


def wing_yawing_moment(base: Loading, delta: Loading, tilt: np.ndarray, S: float, b: float) -> float:
    """Yawing moment (per unit of the perturbation) of a wing whose loading changes by ``delta`` about
    ``base`` while the local relative wind turns by ``tilt`` (rad, + from below): the axial force per span is
    q c cl (tilt − α_i) (lift tilted by the net inflow), linearised. Lifting-line form of Etkin & Reid §5.11
    (the theory behind DATCOM 7.1.2.3 Cnp and 6.2.1.1 Cnδa). Returns ΔCn on S and b (+ nose right)."""
    fx = base.c * (delta.cl * (-base.alpha_i) + base.cl * (tilt - delta.alpha_i))
    return -float(np.sum(base.y * fx * base.weight)) / (S * b)


def wing_clr_strip(base: Loading, S: float, b: float) -> float:
    """Wing Clr = (4 / (S b²)) ∫ c cl y² dy (strip theory, the yaw rate changes the local speed by −r y;
    Etkin & Reid §5.11; gives CL/4 for elliptic loading, DATCOM 7.1.2.2 chart limit). Per r̂."""
    return 4.0 / (S * b * b) * base.integral(base.c * base.cl * base.y**2)


def clda_strip(cl_alpha_wing: float, tau: float, chord_y: np.ndarray, y: np.ndarray, S: float, b: float) -> float:
    """Aileron Clδa by strip integration, (2 CLα_w τ / (S b)) ∫ c y dy over one aileron (Roskam Part VI §10.3.5;
    Nelson 2nd ed. §2.7): the handbook estimate, reported beside the lifting-line value (which keeps the induced
    loss of a partial-span deflection). Per rad of the average deflection."""
    return float(2.0 * cl_alpha_wing * tau / (S * b) * np.trapezoid(chord_y * y, y))


def wing_cnr_strip(base: Loading, cd0_section: float, S: float, b: float) -> float:
    """Wing Cnr = −(4 / (S b²)) ∫ c (cd0 + cl α_i) y² dy (strip theory of the drag change with local speed,
    Etkin & Reid §5.11; DATCOM 7.1.2.3 uses the same two terms, CD0 and CL², from charts). Per r̂."""
    return -4.0 / (S * b * b) * base.integral(base.c * (cd0_section + base.cl * base.alpha_i) * base.y**2)


def wing_cyp_dihedral(roll: Loading, dihedral: float, S: float) -> float:
    """Side force of a rolling wing with dihedral Γ: each panel's lift increment is tilted inboard by Γ, so
    CYp_w = −sin Γ ∫ sgn(y) Δ(c cl) dy / S per p̂ (the lifting-line form of the dihedral term of Roskam Part VI
    eq. 10.52 / DATCOM 7.4.1.1, which writes it as ≈ 3 sin Γ Clp). Small Γ, attached flow."""
    return -math.sin(dihedral) * roll.integral(np.sign(roll.y) * roll.c * roll.cl) / S


def _beta_kappa(mach: float, cl_alpha_section: float) -> tuple[float, float]:
    """β = √(1 − M²) and κ = c_lα/(2π) of the DATCOM charts (c_lα the low-speed section slope, so that κ equals
    (c_lα)_M / (2π/β) under Prandtl–Glauert)."""
    return math.sqrt(1.0 - mach**2), cl_alpha_section / (2.0 * math.pi)


def roll_damping_datcom(aspect_ratio: float, taper: float, sweep_quarter: float, mach: float,
                        cl_alpha_section: float) -> float:
    """Wing roll damping Clp per p̂ = pb/2V, on the wing's own area and span, by USAF DATCOM 7.1.2.1 (Roskam Part VI
    §10.2.6): Clp = (βClp/κ) κ/β with the roll-damping parameter βClp/κ read from the digitised lifting-surface chart
    ``data/roll_damping_parameter.csv`` at βA/κ, λ and Λβ = atan(tan Λ_c/4 / β). Lifting-surface theory: below the
    Prandtl lifting line by 4 % (βA/κ 10) to 16 % (βA/κ 4) for an elliptic wing. Chart ranges βA/κ 1.5–10, λ 0–1,
    Λβ −20° to 70° (end values held). No dihedral or drag terms (small for Γ ≲ 5°)."""
    beta, kappa = _beta_kappa(mach, cl_alpha_section)
    lam_beta = math.atan(math.tan(sweep_quarter) / beta)
    param = charts.family2("roll_damping_parameter", min(max(taper, 0.0), 1.0), beta * aspect_ratio / kappa, lam_beta)
    return -param * kappa / beta


def aileron_rolling_datcom(aspect_ratio: float, taper: float, mach: float, cl_alpha_section: float, eta_in: float,
                           eta_out: float, tau: float) -> float:
    """Clδa per rad of the average aileron deflection (both panels, antisymmetric), by USAF DATCOM 6.2.1.1 (Roskam
    Part VI §10.3.4, Fig. 10.46): Clδa = τ [C′lδ(η_o) − C′lδ(η_i)] κ/β, with the rolling-moment parameter βC′lδ/κ of a
    control from the root to η read from ``data/aileron_rolling_parameter.csv`` at βA/κ and λ (lifting-surface
    theory, 8–12 % below the lifting line at βA/κ 8). Valid for unswept wings (the Λβ = 0 curves only; |Λ_c/4| ≲ 10°),
    βA/κ 2–8 (held outside), a straight-tapered planform of the given taper (a cranked wing is read at tip/root)."""
    beta, kappa = _beta_kappa(mach, cl_alpha_section)
    p = beta * aspect_ratio / kappa
    lam = min(max(taper, 0.0), 1.0)

    def parameter(eta: float) -> float:
        return charts.family2("aileron_rolling_parameter", p, lam, min(max(eta, 0.0), 1.0))

    return tau * (parameter(eta_out) - parameter(eta_in)) * kappa / beta


def dihedral_effect_datcom(aspect_ratio: float, taper: float, mach: float, cl_alpha_section: float,
                           dihedral: float) -> float:
    """Clβ of wing dihedral Γ, per rad of β, on the wing's area and span: −Γ [βC′lδ/κ](η 0 → 1) κ/β. In sideslip
    the normal velocity V β sin Γ changes the section angle by +Γβ on the windward and −Γβ on the leeward panel
    (Etkin & Reid 3rd ed. §5.10; DATCOM 5.1.2.1), i.e. the loading of a full-span antisymmetric control of unit
    angle, read from the lifting-surface chart of :func:`aileron_rolling_datcom` (the lifting line gives about 10 %
    more). Same validity (unswept, βA/κ 2–8); small Γ, attached flow."""
    return -dihedral * aileron_rolling_datcom(aspect_ratio, taper, mach, cl_alpha_section, 0.0, 1.0, 1.0)


def body_kn(xm_over_l: float, l2_over_side_area: float, sqrt_h1_over_h2: float, h_over_w: float) -> float:
    """Empirical wing-body directional factor K_N (per degree) from the DATCOM 5.2.3.1 nomogram (Fig. 5.2.3.1-8;
    Roskam Part VI §10.2.4.1), three digitised panels of straight lines ``data/body_kn_panel{1,2,3}.csv``: x_m/l_B
    and l_B²/S_BS → y1, √(h1/h2) → y2, h/w_max → K_N. Digitised ranges: l_B²/S_BS 2.5–20, √(h1/h2) 0.8–1.6,
    h/w_max 0.5–2 (end lines held outside)."""
    y1 = charts.family("body_kn_panel1", l2_over_side_area, xm_over_l)
    y2 = charts.family("body_kn_panel2", sqrt_h1_over_h2, y1)
    return charts.family("body_kn_panel3", h_over_w, y2)


def body_reynolds_factor(reynolds_length: float) -> float:
    """K_Rl of DATCOM 5.2.3.1 (Roskam Part VI Fig. 10.29) versus the body-length Reynolds number, from
    ``data/body_reynolds_factor_krl.csv`` (straight in log10 Re between 1e6 and 1e9, held outside)."""
    return charts.curve("body_reynolds_factor_krl", math.log10(max(reynolds_length, 1.0)))


def cn_beta_body_datcom(kn: float, krl: float, side_area: float, length: float, S: float, b: float) -> float:
    """Wing-body (fuselage) Cnβ per rad: −57.3 K_N K_Rl (S_BS/S)(l_B/b) (USAF DATCOM 5.2.3.1 eq. 5.2.3.1-a; Roskam
    Part VI eq. 10.42), K_N per degree from :func:`body_kn`, K_Rl from :func:`body_reynolds_factor`. The moment
    reference is the c.g. (x_m). Valid for conventional bodies at small α; the wing's own Cnβ is separate."""
    return -math.degrees(1.0) * kn * krl * side_area / S * length / b
