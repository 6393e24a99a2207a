"""Issue 5, acceptance 1: the c172p geometry against the published Roskam Cessna 182 ("Airplane A") set.

Reference values: Roskam, *Airplane Flight Dynamics and Automatic Flight Controls* Part I, App. B, cruise
(h 5000 ft, U1 220.1 ft/s, W 2650 lb, x_cg 0.264 c-bar), per rad, stability axes, as transcribed in
../shared/notes/prediction.md §5 (the book itself was not opened; two transcriptions disagree on Cmq and
Cmde). Bands from the issue: ±15 % (CLalpha, Clp, CLde), ±30 % (Cmalpha, Cmq, Cmde, Clda), right sign and
within a factor 2 (Clbeta, Cnbeta, CYbeta, Cnr, Clr, Cndr).

Derivatives outside their band are marked xfail(strict) with the reason, so the table stays honest: if a
change brings one inside, the test turns red until the mark is removed. The c172p geometry's own c.g. is the JSBSim
model's loaded c.g. (0.2316 c-bar); this comparison evaluates it at Roskam's cruise condition and c.g. (0.264 c-bar).
Clp and Clda are inside since the DATCOM lifting-surface charts replaced the lifting line (on this wing AVL gives
Clp -0.483 and, at our tau, Clda 0.282: chart 2 % and 7 % from it, the lifting line 13 % and 12 %);
Cnbeta since the DATCOM 5.2.3.1 fuselage term (K_N, K_Rl) replaced Raymer's: its margin (0.57 of Roskam's, the
band ends at 0.5) depends on the reading of the K_Rl chart (docs/prediction.md).
"""

from __future__ import annotations

import pytest

from toolkit import units
from toolkit.predict import predict

ROSKAM_C182 = {
    "CLalpha": 4.41, "Clp": -0.484, "CLde": 0.43,
    "Cmalpha": -0.613, "Cmq": -12.4, "Cmde": -1.122, "Clda": 0.229,
    "Clbeta": -0.0923, "Cnbeta": 0.0587, "CYbeta": -0.393, "Cnr": -0.0937, "Clr": 0.0798, "Cndr": -0.0645,
}
BAND_15, BAND_30, FACTOR_2 = 0.15, 0.30, 2.0
BANDS = {"CLalpha": BAND_15, "Clp": BAND_15, "CLde": BAND_15, "Cmalpha": BAND_30, "Cmq": BAND_30,
         "Cmde": BAND_30, "Clda": BAND_30}

OUTSIDE = {
    "CLalpha": "predicted 5.24 (+19 %): the wing alone by Helmbold (DATCOM 4.1.3.2, A 7.37, section 6.0 /rad) is "
               "4.71, already above 4.41, before the tail's 0.53 (eta S_h/S CLalpha_h (1 - deps/dalpha)); no "
               "build-up reaches 4.41 for A 7.4. The JSBSim c172p truth is 5.33, DATCOM 5.44 and AVL 5.24 on the "
               "same geometry (prediction.md section 4); c182.xml's own CL(alpha) table rises 5.5 /rad",
    "Cmalpha": "predicted -1.46, static margin 0.28 (tail volume 0.74, DATCOM downwash 0.33, Multhopp fuselage "
               "+0.19); the JSBSim truth about its own c.g. is -1.92 (prediction there -1.63). Roskam's own CLq "
               "3.9, CLadot 1.7 and Cmq -12.4 give a tail term of -1.10 (eta V_H CLalpha_h 1.95, deps/dalpha "
               "0.44, arm 3.18 c-bar); its Cmalpha -0.613 then needs +0.43 from fuselage, nacelle and propeller, "
               "2.3x the Multhopp body term: power effects (propeller normal force), not in this method. AVL on this "
               "wing and tail (no body): -1.60, ours without the body term -1.65",
    "Cmq": "predicted -18.0 (+45 %) = 1.1 x 2 eta V_H CLalpha_h l_h/c (Nelson's +10 % for the wing-body): eta "
           "V_H CLalpha_h is 2.55 (eta 1.0 by the DATCOM 4.4.1 wake method for the low tail, 40.2 ft^2 gross "
           "tail, Helmbold 3.44 /rad) while Roskam's CLq 3.9 = 2 eta V_H CLalpha_h implies 1.95 and its Cmq is "
           "exactly -2 x 1.95 x 3.18: a tail 0.77x ours (1.31 x 1.1 = 1.44). AVL on this wing and tail: -17.4",
    "Cmde": "predicted -1.58 (+41 %): tau 0.72 (DATCOM 6.1.1.1) x span 0.865 (AVL: K_b 0.84 x 3-D flap ratio "
            "1.03 on this tail, the same 0.87) x the tail of Cmq. Roskam's CLde 0.43 with its tail "
            "(eta S_h/S CLalpha_h 0.613) means tau x span 0.70; its Cmde/CLde puts the elevator 2.61 c-bar behind "
            "the c.g. against 3.18 from its own Cmq/CLq, so the set is inconsistent: 1.31 (tail) x 1.22 (arm) x "
            "0.89 (tau) = 1.41. The other transcription, -1.369, is consistent with the 3.18 arm (ours 1.16x). AVL "
            "on this wing and tail, at our tau: CLde 0.49, Cmde -1.56",
}


@pytest.fixture(scope="module")
def c172():
    return predict("c172p", 220.1 * units.FT, 5000.0 * units.FT, weight_n=2650.0 * units.LBF, cg_x_frac_mac=0.264)


def test_flight_condition_matches_roskam(c172) -> None:
    # Roskam's cruise CL1 is 0.307 at this weight, speed and altitude (ISA) — checks the condition itself
    assert c172.condition["CL_trim"] == pytest.approx(0.307, rel=0.01)


@pytest.mark.reference
@pytest.mark.parametrize("name", [
    pytest.param(k, marks=pytest.mark.xfail(strict=True, reason=OUTSIDE[k])) if k in OUTSIDE else k
    for k in ROSKAM_C182
])
def test_within_band_of_roskam(c172, name: str) -> None:
    pred, ref = c172.nondimensional_stability[name], ROSKAM_C182[name]
    if name in BANDS:
        assert abs(pred / ref - 1.0) <= BANDS[name], f"{name}: predicted {pred:.4g}, Roskam {ref:.4g}"
    else:
        assert pred * ref > 0, f"{name}: sign differs (predicted {pred:.4g}, Roskam {ref:.4g})"
        assert 1.0 / FACTOR_2 <= pred / ref <= FACTOR_2, f"{name}: predicted {pred:.4g}, Roskam {ref:.4g}"
