"""Digitised handbook charts (toolkit/predict/data) and the methods that read them: every chart names its source;
interpolation reproduces the tabulated points; the charts agree with the theory or limits they were drawn from."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from toolkit.predict import charts
from toolkit.predict import lateral as lat
from toolkit.predict import longitudinal as lon

DATA = Path(charts.DATA)
# Digitisation error of a chart read from a scanned figure: about 1-2 % of full scale.
DIGITISATION = 0.02


@pytest.mark.parametrize("path", sorted(DATA.glob("*.csv")), ids=lambda p: p.stem)
def test_every_chart_names_its_source_and_columns(path: Path) -> None:
    header = " ".join(charts.source_lines(path.stem))
    assert "Roskam" in header or "DATCOM" in header, f"{path.name}: no handbook named"
    assert "SANAID" in header, f"{path.name}: no public source of the digitised values"
    assert "verify against the book" not in header, f"{path.name}: still marked as unverified"
    cols = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.startswith("# columns:")]
    assert len(cols) == 1
    n = len(cols[0].split(":", 1)[1].split(","))
    table = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    assert table.shape[1] == n and table.shape[0] >= 3


def test_family_reproduces_tabulated_points_and_holds_the_ends() -> None:
    table = np.loadtxt(DATA / "flap_lift_effectiveness_theory.csv", delimiter=",", comments="#")
    for p, x, y in table[::7]:
        assert charts.family("flap_lift_effectiveness_theory", p, x) == pytest.approx(y, rel=1e-12)
    top = table[table[:, 0] == table[:, 0].max()]
    x_last = top[:, 1].max()
    assert charts.family("flap_lift_effectiveness_theory", 0.5, 0.9) == pytest.approx(
        charts.family("flap_lift_effectiveness_theory", table[:, 0].max(), x_last))


@pytest.mark.parametrize("cf", [0.1, 0.2, 0.3, 0.4, 0.5])
def test_flap_theory_chart_at_zero_thickness_is_thin_airfoil_theory(cf: float) -> None:
    # the t/c = 0 curve of the theoretical flap effectiveness is Glauert's 2π τ
    chart = charts.family("flap_lift_effectiveness_theory", 0.0, cf)
    assert chart == pytest.approx(2 * math.pi * lon.flap_effectiveness(cf, 1.0), rel=DIGITISATION)


def test_flap_effectiveness_datcom_limits() -> None:
    # an ideal section (c_lα at its theoretical value) has no viscous loss: τ equals the theory chart
    t_c = 0.0
    ideal = lon.flap_effectiveness_datcom(0.3, t_c, lon.section_lift_slope_theory(t_c))
    assert ideal == pytest.approx(lon.flap_effectiveness(0.3, 1.0), rel=DIGITISATION)
    # a lossy section loses effectiveness, a bigger flap gains it, no flap gives nothing
    assert lon.flap_effectiveness_datcom(0.3, 0.12, 5.5) < lon.flap_effectiveness_datcom(0.3, 0.12, 6.5)
    assert lon.flap_effectiveness_datcom(0.2, 0.12, 6.0) < lon.flap_effectiveness_datcom(0.4, 0.12, 6.0)
    assert lon.flap_effectiveness_datcom(0.0, 0.12, 6.0) == pytest.approx(0.0, abs=1e-12)
    # a finite override factor keeps the thin-airfoil form
    assert lon.control_effectiveness(0.25, 0.12, 6.0, 0.85) == pytest.approx(lon.flap_effectiveness(0.25, 0.85))


def test_vertical_tail_effective_aspect_ratio_limits() -> None:
    A = 1.5
    # no horizontal tail (K_H = 0): only the body end plate; a fin far larger than the body sees none
    alone = lat.vt_effective_aspect_ratio(A, 0.5, 30.0, 0.5, 0.0, 0.0)
    assert alone == pytest.approx(A, rel=0.05)
    # a body of about half the fin span raises the effective aspect ratio (end plate), by roughly 1.5-1.65
    body = lat.vt_effective_aspect_ratio(A, 0.5, 2.0, 0.5, 0.0, 0.0)
    assert 1.5 * A < body < 1.7 * A
    # a T-tail (horizontal tail at the fin tip) is a better end plate than a tail at the root
    low = lat.vt_effective_aspect_ratio(A, 0.5, 2.0, 0.6, 0.0, 2.0)
    tee = lat.vt_effective_aspect_ratio(A, 0.5, 2.0, 0.6, 1.0, 2.0)
    assert tee > 1.3 * low


def test_k_v_and_k_i_charts() -> None:
    # k_v: 0.75 for a fin short against the body, 1 for a tall fin (Roskam VI Fig. 10.12)
    assert lat.vt_span_factor(1.0, 1.0) == pytest.approx(0.75, abs=DIGITISATION)
    assert lat.vt_span_factor(5.0, 1.0) == pytest.approx(1.0, abs=DIGITISATION)
    # K_i: 1 for a mid wing, larger for a high wing (-1) than for a low wing (+1)
    assert lat.wing_body_interference_ki(0.0) == pytest.approx(1.0, abs=DIGITISATION)
    assert lat.wing_body_interference_ki(-1.0) > lat.wing_body_interference_ki(1.0) > 1.0


def _trapezoid(aspect_ratio: float, taper: float, cl_alpha: float = 2 * math.pi):
    from toolkit.predict.geometry import Surface

    b = 10.0
    S = b * b / aspect_ratio
    cr = 2 * S / (b * (1 + taper))
    # leading-edge sweep that makes the quarter-chord line unswept
    sweep_le = math.atan(0.25 * (cr - taper * cr) / (b / 2))
    return Surface(area=S, span=b, root_chord=cr, tip_chord=taper * cr, break_y=0.0, sweep_le=sweep_le,
                   thickness_ratio=0.1, cl_alpha_section=cl_alpha)


# Prandtl's lifting line over-predicts antisymmetric loads against lifting-surface theory (the DATCOM charts), the
# more so the lower the aspect ratio; at βA/κ 4-10 the deficit is a few % to about 20 %.
LIFTING_SURFACE_DEFICIT = (0.0, 0.22)


@pytest.mark.parametrize("taper", [0.5, 1.0])
def test_roll_damping_chart_lies_below_the_lifting_line_and_tends_to_it(taper: float) -> None:
    from toolkit.predict import liftingline as ll

    deficits = []
    for A in (4.0, 6.0, 10.0):
        w = _trapezoid(A, taper)
        lifting_line = ll.solve(w, lambda y, w=w: y / (w.span / 2)).rolling_moment()
        chart = lat.roll_damping_datcom(A, taper, 0.0, 0.0, 2 * math.pi)
        deficits.append(1.0 - chart / lifting_line)
    lo, hi = LIFTING_SURFACE_DEFICIT
    assert all(lo < d < hi for d in deficits), deficits
    assert deficits[0] > deficits[1] > deficits[2]  # the gap closes as the aspect ratio grows
    # Prandtl-Glauert: at M 0.5 the damping of the same wing grows (βA/κ smaller, κ/β larger)
    assert lat.roll_damping_datcom(6.0, taper, 0.0, 0.5, 2 * math.pi) < lat.roll_damping_datcom(6.0, taper, 0.0, 0.0,
                                                                                                 2 * math.pi)


@pytest.mark.parametrize(("A", "taper"), [(4.0, 0.5), (8.0, 0.5), (8.0, 1.0)])
def test_aileron_chart_against_the_lifting_line(A: float, taper: float) -> None:
    from toolkit.predict import liftingline as ll

    w = _trapezoid(A, taper)
    # a control from 40 % to 95 % semi-span, unit section angle change (tau delta = 1) on both panels
    lifting_line = ll.solve(w, lambda y: np.where((np.abs(y) >= 2.0) & (np.abs(y) <= 4.75), -np.sign(y),
                                                  0.0)).rolling_moment()
    chart = lat.aileron_rolling_datcom(A, taper, 0.0, 2 * math.pi, 0.4, 0.95, 1.0)
    lo, hi = LIFTING_SURFACE_DEFICIT
    assert lo < 1.0 - chart / lifting_line < hi
    # no control, no moment; the curve rises monotonically towards the tip
    assert lat.aileron_rolling_datcom(A, taper, 0.0, 2 * math.pi, 0.5, 0.5, 1.0) == pytest.approx(0.0, abs=1e-12)
    values = [charts.family2("aileron_rolling_parameter", A, taper, e) for e in np.linspace(0, 1, 11)]
    assert values[0] == pytest.approx(0.0, abs=DIGITISATION) and all(np.diff(values) > 0)


def test_kn_nomogram_structure() -> None:
    # the second panel multiplies by about sqrt(h1/h2) (its lines through a common point near the origin); the
    # digitised slopes depart from sqrt(h1/h2) by up to 3 % (0.778 at 0.8): 2 digitisation errors
    for p in (0.8, 1.0, 1.2, 1.4, 1.6):
        assert charts.family("body_kn_panel2", p, 2.0) == pytest.approx(2.0 * p, rel=2 * DIGITISATION)
    # a c.g. further aft (longer lever to the destabilising nose) or a stubbier body (l^2/S small) raises K_N
    base = lat.body_kn(0.3, 8.0, 1.2, 1.0)
    assert lat.body_kn(0.5, 8.0, 1.2, 1.0) > base
    assert lat.body_kn(0.3, 5.0, 1.2, 1.0) > base
    assert 0.0 < base < 0.005  # per degree: the chart's range
    # K_Rl: 1 at Re 1e6, growing with the body Reynolds number
    assert lat.body_reynolds_factor(1e6) == pytest.approx(1.0)
    assert 1.0 < lat.body_reynolds_factor(1e7) < lat.body_reynolds_factor(1e8) < 2.1


def test_datcom_and_raymer_fuselage_cn_beta_agree_for_the_c172() -> None:
    # two independent fuselage methods (DATCOM 5.2.3.1 nomogram, Raymer eq. 16.47) on the same body: a chart
    # read wrongly by a factor (per degree vs per rad, a misplaced panel) would show here
    from toolkit import units
    from toolkit.predict import predict

    p = predict("c172p", 220.1 * units.FT, 5000.0 * units.FT, weight_n=2650.0 * units.LBF, cg_x_frac_mac=0.264)
    datcom, raymer = p.details["Cnbeta_body"], p.details["Cnbeta_body_raymer"]
    assert datcom < 0 and raymer < 0
    assert 1 / 1.5 < datcom / raymer < 1.5


def test_dihedral_effect_is_the_full_span_antisymmetric_loading() -> None:
    from toolkit.predict import liftingline as ll

    w = _trapezoid(8.0, 0.5)
    gamma = math.radians(5.0)
    lifting_line = ll.solve(w, lambda y: gamma * np.sign(y)).rolling_moment()
    chart = lat.dihedral_effect_datcom(8.0, 0.5, 0.0, 2 * math.pi, gamma)
    assert chart < 0.0 and lifting_line < 0.0  # positive dihedral: stable (negative) Clβ
    lo, hi = LIFTING_SURFACE_DEFICIT
    assert lo < 1.0 - chart / lifting_line < hi
    # linear in Γ (small angles)
    assert lat.dihedral_effect_datcom(8.0, 0.5, 0.0, 2 * math.pi, 2 * gamma) == pytest.approx(2 * chart, rel=1e-12)
