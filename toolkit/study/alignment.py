"""Time-skew correction of a measured record (data compatibility, Jategaonkar 2015, Sect. 10.2): each channel's
known acquisition chain — the suite's anti-alias filter (2nd-order Butterworth), its pure latency, and the hold of a
channel sampled slower than the grid — undone on the suite's grid, so that every channel stands at the same time.

A channel at the grid rate is corrected by the exact phase of its chain: its spectrum (of the even extension of the
record, continuous at both ends) times exp(+j·2πf·τ)·exp(−j·arg B(j2πf)), B the analog Butterworth
1/(1 + √2·s/ωc + s²/ωc²) (Butterworth 1930; Oppenheim & Schafer 2010, Sect. 7.2). The earlier treatment, an advance
by τ + √2/(2π·fc) (the filter's low-frequency group delay) by linear interpolation, was two approximations: the
filter's phase beyond its linear term (−(√2/3)·x³, x = f/fc), and the interpolation's own low-pass, gain
1 − d(1 − d)·(2πfΔt)²/2 for an advance by d of a sample: on a 0.5-5 Hz multisine through the fti chains −0.10 % on
the rate gyros and accelerometers (9.5 ms), −0.38 % on the vanes (12.5 ms), a different gain on each output, which the
estimated derivatives take up (docs/inputs.md, "The fti acquisition in the pre-processing").

The filter's gain |B| = 1/√(1 + x⁴) is not divided out (near the Nyquist frequency 1/|B| would raise the white noise
several-fold). Instead every channel at the grid rate gets the gains of the suite's other filters, zero phase
(``matched_gain``, the default): each then carries the same real gain Π|B_f| of the suite's distinct cut-offs, which
keeps the input-output relation of LTI dynamics exact over the whole band (matched filtering). In the low band the
gain is 1 − x⁴/2 (−0.04 % at 5 Hz for 30 Hz), but the surfaces have content up to the Nyquist frequency (the servo's
response to each step), to which the model's accelerations and rates answer at once; with the phase alone the model
saw that content unfiltered against filtered outputs (trainer comparison, 40 paired runs: Cmδe +0.30 σ_emp against
the matched gains). The price: the noise of the channels it filters (surfaces, attitudes) is coloured above fc.

A channel held at a lower rate (``hold_s`` > 0: ArduPilot's 10 Hz airspeed, its 25 Hz servo commands) is a staircase,
not a band-limited signal: a band-limited shift would ring at every step. It is advanced by its low-frequency delay
(latency + filter + half the hold) by linear interpolation, the reconstruction of its hold.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from toolkit.timehistory import TimeHistory


@dataclass(frozen=True)
class Acquisition:
    """A channel's known acquisition chain: pure latency [s], 2nd-order Butterworth cut-off [Hz] (None: no filter),
    the hold interval [s] of a channel updated slower than the grid (0: at the grid rate)."""

    latency_s: float = 0.0
    antialias_hz: float | None = None
    hold_s: float = 0.0

    @property
    def delay_s(self) -> float:
        """The chain's low-frequency delay: latency, √2/(2π·fc), half the hold."""
        tau = self.latency_s + 0.5 * self.hold_s
        return tau + (butterworth_delay_s(self.antialias_hz) if self.antialias_hz else 0.0)

    def __bool__(self) -> bool:
        return self.delay_s > 0


def butterworth_delay_s(cutoff_hz: float) -> float:
    """Low-frequency group delay of the 2nd-order Butterworth low-pass, √2/(2π·fc) [s]."""
    return math.sqrt(2.0) / (2.0 * math.pi * cutoff_hz)


def butterworth_response(f: np.ndarray, cutoff_hz: float) -> np.ndarray:
    """The analog 2nd-order Butterworth's frequency response at ``f`` [Hz]."""
    s = 1j * np.asarray(f, float) / cutoff_hz
    return 1.0 / (1.0 + math.sqrt(2.0) * s + s * s)


def align(th: TimeHistory, chains: Mapping[str, float | Acquisition], matched_gain: bool = True,
          white: Collection[str] = ()) -> TimeHistory:
    """Every channel of ``chains`` corrected for its chain (module docstring); a number is a pure latency [s].
    ``matched_gain``: every channel at the grid rate carries the gain of all the suite's filters (module docstring);
    False: the phase alone is corrected. ``white``: channels left without the matched gain — readings the estimator
    takes as measurements with white noise (the sensed surfaces of ``toolkit.study.surface_states``), whose noise
    the gain would colour (trainer study flight, lateral filter error: Lδa −3.99σ with the gain, within 3σ without)."""
    acq = {n: (c if isinstance(c, Acquisition) else Acquisition(latency_s=float(c))) for n, c in chains.items()}
    f = np.fft.rfftfreq(2 * th.n, _step(th))
    new = {}
    for n in th.names:
        a = acq.get(n, Acquisition())
        if a.hold_s > 0:
            new[n] = np.interp(th.time + a.delay_s, th.time, th[n])
            continue
        gain = _matched_gain(f, acq, th, a.antialias_hz) if matched_gain and n not in white else np.ones(f.size)
        phase = 2.0 * math.pi * f * a.latency_s
        if a.antialias_hz:
            phase = phase - np.angle(butterworth_response(f, a.antialias_hz))
        if not np.any(phase) and np.all(gain == 1.0):
            continue
        new[n] = _filtered(np.asarray(th[n], float), gain * np.exp(1j * phase))
    meta = {n: a.delay_s for n, a in acq.items() if a}
    return th.with_channels(new, {n: th.units[n] for n in new}).with_meta(time_aligned_s=meta)


def matched(th: TimeHistory, names: Sequence[str], chains: Mapping[str, float | Acquisition]) -> TimeHistory:
    """The channels ``names`` (unfiltered, at the grid rate: the surfaces the pre-processing reconstructs from held
    servo commands) given the gain of the suite's filters, zero phase, as ``align`` gives its unfiltered channels."""
    acq = {n: (c if isinstance(c, Acquisition) else Acquisition(latency_s=float(c))) for n, c in chains.items()}
    f = np.fft.rfftfreq(2 * th.n, _step(th))
    gain = _matched_gain(f, acq, th, None)
    if np.all(gain == 1.0):
        return th
    new = {n: _filtered(np.asarray(th[n], float), gain.astype(complex)) for n in names if n in th}
    return th.with_channels(new, {n: th.units[n] for n in new})


def _step(th: TimeHistory) -> float:
    return float(th.time[-1] - th.time[0]) / (th.n - 1) if th.n > 1 else 1.0


def _matched_gain(f: np.ndarray, acq: Mapping[str, Acquisition], th: TimeHistory, own: float | None) -> np.ndarray:
    """Π|B_fc(f)| over the distinct cut-offs of the record's grid-rate channels, less the channel's own filter."""
    cutoffs = sorted({a.antialias_hz for n, a in acq.items() if a.antialias_hz and not a.hold_s and n in th})
    gain = np.ones(f.size)
    for fc in cutoffs:
        if fc != own:
            gain = gain * np.abs(butterworth_response(f, fc))
    return gain


def _filtered(x: np.ndarray, response: np.ndarray) -> np.ndarray:
    """``x`` through ``response`` (on the rfft bins of its even extension, length 2N): continuous at both ends, so a
    record that starts from trim keeps its start."""
    ext = np.concatenate([x, x[::-1]])
    return np.fft.irfft(np.fft.rfft(ext) * response, ext.size)[: x.size]
