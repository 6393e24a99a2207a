"""Longitudinal structures with the power effects a propeller aircraft's model has (issue 19): ``lon_slipstream``
and ``lon_power``, both ``lon_nonlinear`` (``toolkit.study.structures``) with a changed pitching moment; and
``lon_drag``, ``lon_nonlinear`` with the elevator's drag CDδe·δe alone (any aircraft; ``LonDrag``).

``lon_slipstream``: the elevator works on the propeller slipstream's dynamic pressure, not the free stream's
(the stock JSBSim c172p: Cmδe × ``aero/function/qbar-induced-psf``). With the actuator-disk slipstream
q̄_s = ½ρu² + T/A (``propulsion.slipstream_dynamic_pressure``; A the disk area of the model's propeller, read from
its XML; u = V cos α the speed along the thrust axis; T the thrust, a known input of the rehearsal) the elevator
term of Cm is Cmδe·δe·σ/σ0 with σ = q̄_s/q̄ and σ0 its trim value, so ∂Cm/∂δe at trim is Cmδe — the simulator
truth's local derivative, the same footing as every other structure. δe is the surface position (trim included),
so a thrust or speed change moves the trim elevator's moment too: the speed dependence ``lon_nonlinear`` lacks.

``lon_power``: ``lon_slipstream`` plus Cmα2·(α − α_trim)² in Cm — on the c172p the aerodynamic reference point
sits 0.39 c̄ above the c.g., so the lift (CL·sin α) and drag (tabulated, nonlinear in α) transferred to the c.g.
bend Cm(α); about the trim α it leaves Cmα the tangent at trim — and CDδe·δe in CD (the c172p's drag of the
elevator, 0.06·|δe|, is 47 % of its CD excursion at 2°; the truth's CDde is its slope at the trim elevator).

Measured on the c172p in calm air (``benchmarks/bench_c172p_lon_terms.py``, equation error on JSBSim's own moment,
2° elevator): lon_nonlinear's regressors leave 0.94 % of the Cm excursion and give Cmα +12.9 %, Cmq −49.5 %;
with the slipstream 0.59 %, Cmα −0.7 %, Cmq +1.4 %; with the slipstream and α² 0.22 %, Cmα −0.1 %, Cmq −0.8 %.
The thrust line's moment: the structure's q̇ = q̄Sc̄·Cm/Iyy must also explain JSBSim's propulsive moment (the
truth excludes it); its trim part is not ∝ q̄, so Cm0·q̄ cannot absorb it. On the moment the structure sees (aero +
propulsive) slipstream and α² leave Cmα −6.0 %, Cmq +21.7 %; with T·zT (zT the thrust line's offset below the c.g.,
estimated) Cmα +0.1 %, Cmq −0.7 %, zT 0.274 m — the model's own value is 0.283 m (thruster z against the loaded
c.g.: empty weight, pilot, fuel; ``propulsion.loaded_cg``). Both structures carry T·zT with zT held at the model's
value when the XML's mass is the trim's (estimated freely, output error drifted to zT = −0.48 m, Cmα̇ = +1.2).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from toolkit.errors import InputError
from toolkit.study.blocks import LON_PARAMETERS, lon_force_coefficients, pitch_coefficient
from toolkit.study.lon_gust import GUST_STATES, LonGust
from toolkit.study.propulsion import Propeller, model_mass_kg, propellers, slipstream_dynamic_pressure
from toolkit.study.registry import Structure
from toolkit.study.structures import LonHooks, LonNonlinear

# zT is held at the model's value when the XML's loaded mass is the trim's within this fraction (a fuel or payload
# override moves the c.g.; then zT is estimated from that start). The c172p: 852.754 kg both.
MASS_MATCH_REL = 0.005


class ElevatorDrag(LonHooks):
    """CDδe·δe added to CD when ``drag`` (the elevator's drag; δe the surface position, trim included, so CD0 + CDδe·δe
    keeps CDδe the slope at the trim elevator, the truth's definition)."""

    derivatives: ClassVar[tuple[str, ...]]
    drag: ClassVar[bool] = True

    def force_model(self) -> Any:
        if not self.drag:
            return super().force_model()
        alpha0 = self.trim.state["alpha"]
        i_cdde = self.derivatives.index("CDde")

        def forces(c: tuple, al: Any, q: Any, de: Any, k: Any) -> tuple[Any, Any]:
            CD, CL = lon_force_coefficients(c, al, q, de, k, alpha0)
            return CD + c[i_cdde] * de, CL
        return forces


class PowerEffects(ElevatorDrag):
    """The power-effect terms of the module docstring on any longitudinal structure with ``LonHooks``: the
    slipstream on the elevator and T·zT always, Cmα2 with ``alpha2``, CDδe with ``drag``."""

    name: ClassVar[str]
    derivatives: ClassVar[tuple[str, ...]]
    alpha2: ClassVar[bool] = False
    drag: ClassVar[bool] = False

    def _propellers(self) -> tuple[Propeller, ...]:
        props = propellers(self.scenario.aircraft)
        if not props:
            raise InputError(f"structure '{self.name}' needs a propeller in the model of '{self.scenario.aircraft}' "
                             "(a thruster file with a <diameter>); it has none")
        return props

    @property
    def extra_start(self) -> dict[str, float]:  # type: ignore[override]
        starts = {"zT": float(np.mean([p.below_cg_m for p in self._propellers()]))}
        return {**starts, **{n: 0.0 for n in self.derivatives[len(LON_PARAMETERS):] if n not in starts}}

    def extra_fixed(self) -> tuple[str, ...]:
        """zT is known when the model's XML loads the mass the trim flies (its c.g. then is the flown one)."""
        mass = model_mass_kg(self.scenario.aircraft)
        return ("zT",) if abs(mass - self.trim.mass_kg) <= MASS_MATCH_REL * self.trim.mass_kg else ()

    def pitch_model(self) -> Any:
        trim = self.trim
        area = sum(p.disk_area_m2 for p in self._propellers())
        rho, alpha0 = trim.rho_kgm3, trim.state["alpha"]
        V0 = trim.state["V"]
        S, cbar = trim.geometry["S_m2"], trim.geometry["cbar_m"]
        half_rho = 0.5 * rho
        sigma0 = float(slipstream_dynamic_pressure(half_rho * (V0 * np.cos(alpha0)) ** 2, trim.thrust_N, area)) / (
            half_rho * V0 * V0)
        i_zt = self.derivatives.index("zT")
        i_a2 = self.derivatives.index("Cmalpha2") if self.alpha2 else -1

        def pitch(c: tuple, al: Any, q: Any, aldot: Any, de: Any, k: Any, V: Any, T: Any) -> Any:
            qbar = half_rho * V * V
            u = V * np.cos(al)
            ratio = slipstream_dynamic_pressure(half_rho * u * u, T, area) / qbar / sigma0
            # the thrust line's moment T·zT as a Cm: q̇ = q̄Sc̄·Cm/Iyy then carries T·zT/Iyy
            cm = pitch_coefficient(c[:13], al, q, aldot, de * ratio, k) + c[i_zt] * T / (qbar * S * cbar)
            if i_a2 >= 0:
                dal = al - alpha0
                cm = cm + c[i_a2] * dal * dal
            return cm
        return pitch



POWER_TERMS = "Cmδe on the propeller slipstream's dynamic pressure, the thrust line's moment T·zT"
ALL_POWER_TERMS = f"{POWER_TERMS}, Cmα2·(α − α_trim)², the elevator's drag CDδe·δe"
POWER_PARAMETERS = (*LON_PARAMETERS, "zT", "Cmalpha2", "CDde")


class LonSlipstream(PowerEffects, LonNonlinear):
    """``lon_nonlinear`` with Cmδe on the propeller slipstream's dynamic pressure and the thrust line's moment
    (module docstring)."""

    name = "lon_slipstream"
    terms = POWER_TERMS
    derivatives: ClassVar[tuple[str, ...]] = (*LON_PARAMETERS, "zT")


class LonPower(LonSlipstream):
    """``lon_slipstream`` plus Cmα2·(α − α_trim)² and CDδe·δe (module docstring)."""

    name = "lon_power"
    terms = ALL_POWER_TERMS
    alpha2 = True
    drag = True
    derivatives: ClassVar[tuple[str, ...]] = POWER_PARAMETERS


DRAG_TERMS = "the elevator's drag CDδe·δe"


class LonDrag(ElevatorDrag, LonNonlinear):
    """``lon_nonlinear`` with the elevator's drag CDδe·δe and nothing else: what every elevator adds, propeller or not,
    without the slipstream. On the J3Cub in calm air (71 KTAS, study seed, FE, 30 % priors) the drag is what makes
    ``lon_power``'s BIC the lower one (its −2 ln L 1362 below ``lon_nonlinear``'s, this structure's 1368; the
    slipstream alone raises it by 41), while the slipstream moves the α̇ term along the direction short-period data
    cannot resolve (Cmα +14 %, Cmq −18 %): with the drag alone Cmα +1.0 %, Cmq −3.8 % (docs/study.md, "The J3Cub's
    longitudinal axis")."""

    name = "lon_drag"
    terms = DRAG_TERMS
    derivatives: ClassVar[tuple[str, ...]] = (*LON_PARAMETERS, "CDde")
    extra_start: ClassVar[Mapping[str, float]] = {"CDde": 0.0}


class LonGustPower(PowerEffects, LonGust):
    """``lon_gust`` (gust states) with the terms of ``lon_power``; start values from ``lon_power``'s equation
    error."""

    name = "lon_gust_power"
    terms = f"JSBSim's gusts as states, {ALL_POWER_TERMS}"
    alpha2 = True
    drag = True
    derivatives: ClassVar[tuple[str, ...]] = POWER_PARAMETERS

    def start_structure(self) -> Structure:
        return LonPower(self.trim, self.scenario, self.measured).build()


class LonGust6Power(LonGustPower):
    """``lon_gust_power`` with all six of JSBSim's gusts as states and the time-varying extended Kalman filter
    (``fem_ekf``): the east gust, the roll gust and the yaw gust that bank and heading wander rotate into the
    aircraft's x-z plane (``LonGust``'s output equation then gives JSBSim's α to 2e-12 rad). Their intensities are
    held at the spec's turbulence (not identifiable from the longitudinal outputs); a constant gain linearised at
    φ ≈ ψ ≈ 0 cannot see them, the EKF, linearised along the flight, does. For an aircraft flown wings-free
    (no roll and heading hold); on the c172p in light turbulence at 3000 ft it took run 4 of the seven master
    seeds from Cmα +11.2σ, Cmq −9.8σ to +0.9σ, −1.0σ (docs/study.md, "The longitudinal axis in turbulence")."""

    name = "lon_gust6_power"
    terms = f"all six of JSBSim's gusts as states (east, roll, yaw too), an extended Kalman filter, {ALL_POWER_TERMS}"
    carried_gusts: ClassVar[tuple[str, ...]] = GUST_STATES
    fem_formulation: ClassVar[str] = "ekf"


SIDESLIP_TERMS = "the sideslip's drag CDβ2·β² (β air-relative: the vane's, or the inertial β less the gust)"


class SideslipDrag(LonHooks):
    """CDβ2·β² added to CD, β the measured sideslip (an input of the gust structures): every airframe's drag grows
    with the sideslip, and in turbulence the lateral gusts make β a disturbance of the x-force (the stock JSBSim
    models: CD_β·|β|, 0.17-0.19 per rad on the c172p and the J3Cub, β rms about 1° in light turbulence on the
    J3Cub). Without it the u-gust state takes up that x-force, as it took up a wrong thrust speed exponent (Cmα +5 %,
    Cmq −7.5 %: docs/study.md, "Thrust as the flight knows it"). β² rather than |β|: smooth for the EKF's Jacobians,
    and |β|'s variance is 88 % β²'s for a Gaussian β."""

    derivatives: ClassVar[tuple[str, ...]]

    def sideslip_drag(self) -> Any:
        i = self.derivatives.index("CDbeta2")

        def drag(c: tuple, beta: Any) -> Any:
            return c[i] * beta * beta
        return drag


class LonGust6PowerBeta(SideslipDrag, LonGust6Power):
    """``lon_gust6_power`` with the sideslip's drag (``SideslipDrag``)."""

    name = "lon_gust6_power_beta"
    terms = f"all six of JSBSim's gusts as states, an extended Kalman filter, {ALL_POWER_TERMS}, {SIDESLIP_TERMS}"
    derivatives: ClassVar[tuple[str, ...]] = (*POWER_PARAMETERS, "CDbeta2")
