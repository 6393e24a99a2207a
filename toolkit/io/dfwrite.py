"""Write a simulated record as an ArduPilot DataFlash ``.bin`` that pymavlink's DFReader (and MAVExplorer,
UAVLogViewer) read like a flight log.

The binary layout follows ../shared/notes/mavlink.md section 8 and pymavlink's DFReader: every record is
``A3 95 <type>`` then the little-endian packed fields of its FMT format; FMT (type 128, 89 bytes) defines each
type; FMTU + UNIT + MULT give units and multipliers (ArduPilot ≥ 3.6 style). Message layouts follow
ArduPlane 4.x (instance fields ``I``/``C``, float AETR); rates are those of ArduPlane with the default
logging bitmask (mavlink.md sections 2 and 6): IMU 50 Hz, ATT/RCOU/RCIN/AETR/CTUN/XKF1/XKF2 25 Hz,
ARSP/BARO/AOA 10 Hz, GPS 5 Hz. Every logged value is a sample of the record (no interpolation), so the
round trip is exact at the logged instants up to the logged quantization (0.01° for ATT/XKF1 angles,
1 µs PWM, 0.01 m/s wind, float32 elsewhere). PARM holds the SERVOn_* of the calibration and the LOG_BITMASK and
SCHED_LOOP_RATE under which ArduPlane would log at the chosen rates (``toolkit.io.advice.setup_params``).

Records are built per type as numpy byte matrices and interleaved by time stamp in one vectorised scatter.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from toolkit.atomic import atomic_path
from toolkit.errors import InputError
from toolkit.io.advice import setup_bits, setup_params
from toolkit.io.dataflash import _FORMAT
from toolkit.io.servos import ServoSet
from toolkit.io.synth import Flight, decimate, flight_from_record
from toolkit.io.unit_table import MULT_IDS, UNIT_IDS
from toolkit.timehistory import TimeHistory

RATES_HZ: dict[str, float] = {"IMU": 50.0, "ATT": 25.0, "RCOU": 25.0, "RCIN": 25.0, "AETR": 25.0, "CTUN": 25.0,
                              "XKF1": 25.0, "XKF2": 25.0, "ARSP": 10.0, "BARO": 10.0, "AOA": 10.0, "GPS": 5.0}
FIRMWARE_TEXT = "ArduPlane (sysid-toolkit export, simulated record)"  # MSG text: at most 64 bytes


@dataclass(frozen=True)
class MsgDef:
    type: int
    name: str
    format: str
    columns: tuple[str, ...]
    units: str
    mults: str

    @property
    def dtype(self) -> np.dtype:
        return np.dtype([(c, _FORMAT[f][0]) for c, f in zip(self.columns, self.format, strict=True)])

    @property
    def length(self) -> int:
        return self.dtype.itemsize + 3


def _defs() -> dict[str, MsgDef]:
    rows = [
        ("FMTU", "QBNN", "TimeUS,FmtType,UnitIds,MultIds", "s---", "F---"),
        ("UNIT", "QbZ", "TimeUS,Id,Label", "s--", "F--"),
        ("MULT", "Qbd", "TimeUS,Id,Mult", "s--", "F--"),
        ("PARM", "QNff", "TimeUS,Name,Value,Default", "s---", "F---"),
        ("MSG", "QZ", "TimeUS,Message", "s-", "F-"),
        ("MODE", "QMBB", "TimeUS,Mode,ModeNum,Rsn", "s---", "F---"),
        ("ORGN", "QBLLe", "TimeUS,Type,Lat,Lng,Alt", "s-DUm", "F-GGB"),
        ("IMU", "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz",
         "s#EEEooo--O--zz", "F-000000--0--00"),
        ("ATT", "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF",
         "sddddhhdh-", "FBBBBBBBB-"),
        ("ARSP", "QBffcffBBfB", "TimeUS,I,Airspeed,DiffPress,Temp,RawPress,Offset,U,H,Hfp,Pri",
         "s#nPOPP----", "F-00B00----"),
        ("BARO", "QBffcfIffB", "TimeUS,I,Alt,Press,Temp,CRt,SMS,Offset,GndTemp,H", "s#mPOnsmO-", "F-00B0C?0-"),
        ("GPS", "QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U",
         "s#-s-S-DUmnhnh-", "F--C--BGGB0000-"),
        ("XKF1", "QBccCfffffffccce", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH",
         "s#ddhnnnnmmmkkkm", "F-BBB0000000BBBB"),
        ("XKF2", "QBccccchhhhhh", "TimeUS,C,AX,AY,AZ,VWN,VWE,MN,ME,MD,MX,MY,MZ", "s#ooonn------",
         "F-BBBBB------"),
        ("RCOU", "Q" + "H" * 14, "TimeUS," + ",".join(f"C{i}" for i in range(1, 15)), "s" + "Y" * 14, "F" + "-" * 14),
        ("RCIN", "Q" + "H" * 14, "TimeUS," + ",".join(f"C{i}" for i in range(1, 15)), "s" + "Y" * 14, "F" + "-" * 14),
        ("AETR", "Qfffffff", "TimeUS,Ail,Elev,Thr,Rudd,Flap,Steer,SS", "s-------", "F-------"),
        ("CTUN", "Qccccffffff", "TimeUS,NavRoll,Roll,NavPitch,Pitch,ThO,RdrOut,ThD,As,SAs,E2T", "sdddd---nn-",
         "FBBBB------"),
        ("AOA", "Qff", "TimeUS,AOA,SSA", "sdd", "F00"),
        ("SIDS", "QBfffffff", "TimeUS,Ax,Mag,FSt,FSp,TFin,TC,TR,TFout", "s--zzssss", "F--------"),
        ("SIDD", "Qfffffffff", "TimeUS,Time,Targ,F,Gx,Gy,Gz,Ax,Ay,Az", "ss-zkkkooo", "F---------"),
        # the toolkit's card script (toolkit/report/lua_script.py: logger:write("SIDX", ..., "BBBBfH", ...))
        ("SIDX", "QBBBBfH", "TimeUS,Id,Pass,Step,St,Defl,PWM", "s----dY", "F------"),
    ]
    return {name: MsgDef(k + 1, name, fmt, tuple(cols.split(",")), u, m)
            for k, (name, fmt, cols, u, m) in enumerate(rows)}


DEFS = _defs()
_FMT_DTYPE = np.dtype([("Type", "u1"), ("Length", "u1"), ("Name", "S4"), ("Format", "S16"), ("Columns", "S64")])


def _scaled(fmt_char: str, values: np.ndarray) -> np.ndarray:
    """Engineering values → stored integers/floats for a format character (inverse of the reader)."""
    mult = _FORMAT[fmt_char][1]
    v = np.asarray(values, dtype=float)
    if mult is not None:
        v = np.round(v / mult)
    elif fmt_char in "bBhHiIqQM":
        v = np.round(v)
    return v


def _pack(d: MsgDef, n: int, cols: Mapping[str, object]) -> np.ndarray:
    """(n, length) uint8 matrix of complete records of type ``d``; missing columns are zero."""
    rec = np.zeros(n, dtype=d.dtype)
    for c, f in zip(d.columns, d.format, strict=True):
        if c in cols:
            val = cols[c]
            kind = d.dtype[c].kind
            if kind == "S":
                rec[c] = val
                continue
            v = _scaled(f, np.broadcast_to(np.asarray(val, float), (n,)))
            if kind in "iu":  # saturate like a C cast with clamping would, never wrap around
                info = np.iinfo(d.dtype[c])
                v = np.clip(v, info.min, info.max)
            rec[c] = v
    out = np.empty((n, d.length), dtype=np.uint8)
    out[:, 0], out[:, 1], out[:, 2] = 0xA3, 0x95, d.type
    out[:, 3:] = rec.view(np.uint8).reshape(n, d.length - 3)
    return out


def _fmt_records() -> np.ndarray:
    defs = list(DEFS.values())
    rec = np.zeros(len(defs) + 1, dtype=_FMT_DTYPE)
    rec[0] = (128, 89, b"FMT", b"BBnNZ", b"Type,Length,Name,Format,Columns")
    for k, d in enumerate(defs, start=1):
        rec[k] = (d.type, d.length, d.name.encode(), d.format.encode(), ",".join(d.columns).encode())
    out = np.empty((rec.size, 89), dtype=np.uint8)
    out[:, 0], out[:, 1], out[:, 2] = 0xA3, 0x95, 128
    out[:, 3:] = rec.view(np.uint8).reshape(rec.size, 86)
    return out


def _blocks(fl: Flight, rates: Mapping[str, float]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(time_us, records) per message type: header messages first, then the data streams."""
    t0 = int(fl.time_us[0])
    v = fl.values
    blocks: list[tuple[np.ndarray, np.ndarray]] = [(np.full(len(DEFS) + 1, -1, dtype=np.int64), _fmt_records())]
    units = sorted(UNIT_IDS.items())
    mults = sorted(MULT_IDS.items())
    head: list[tuple[str, int, Mapping[str, ArrayLike]]] = [
        ("UNIT", len(units), {"Id": [ord(k) for k, _ in units], "Label": [lab.encode() for _, lab in units]}),
        ("MULT", len(mults), {"Id": [ord(k) for k, _ in mults], "Mult": [m for _, m in mults]}),
        ("FMTU", len(DEFS), {"FmtType": [d.type for d in DEFS.values()],
                             "UnitIds": [d.units.encode() for d in DEFS.values()],
                             "MultIds": [d.mults.encode() for d in DEFS.values()]}),
        ("MSG", 2, {"Message": [FIRMWARE_TEXT.encode(), b"steady wind %.2f %.2f %.2f m/s NED" % fl.wind_ned]}),
        ("PARM", len(fl.params) or 0, {"Name": [k.encode() for k in fl.params], "Value": list(fl.params.values()),
                                       "Default": list(fl.params.values())}),
        ("MODE", 1, {"Mode": 0, "ModeNum": 0, "Rsn": 1}),
        ("ORGN", 1, {"Type": 0, "Lat": fl.origin[0], "Lng": fl.origin[1], "Alt": fl.origin[2]}),
    ]
    for name, n, cols in head:
        if n:
            c = {k: np.asarray(x) for k, x in cols.items()}
            blocks.append((np.full(n, t0, dtype=np.int64), _pack(DEFS[name], n, {"TimeUS": t0, **c})))

    def stream(name: str, cols: Mapping[str, ArrayLike]) -> None:
        idx = decimate(fl.time_us, rates[name])
        sel = {k: (np.asarray(x)[idx] if np.ndim(x) else x) for k, x in cols.items()}
        blocks.append((fl.time_us[idx], _pack(DEFS[name], idx.size, {"TimeUS": fl.time_us[idx], **sel})))

    imu_rate = rates["IMU"]
    stream("IMU", {k: v[k] for k in ("GyrX", "GyrY", "GyrZ", "AccX", "AccY", "AccZ")} |
           {"T": 40.0, "GH": 1, "AH": 1, "GHz": imu_rate, "AHz": imu_rate})
    att: dict[str, ArrayLike] = {"Roll": v["Roll"], "Pitch": v["Pitch"], "Yaw": v["Yaw"], "DesRoll": v["Roll"],
                                 "DesPitch": v["Pitch"], "DesYaw": v["Yaw"], "AEKF": 3}
    stream("ATT", att)
    stream("ARSP", {"Airspeed": v["EAS"], "DiffPress": v["DiffPress"], "RawPress": v["DiffPress"],
                    "Temp": v["Temp"], "U": 1, "H": 1})
    stream("BARO", {"Alt": v["Alt"], "Press": v["Press"], "Temp": v["Temp"], "CRt": v["CRt"],
                    "SMS": fl.time_us // 1000, "GndTemp": float(v["Temp"][0]), "H": 1})
    gms = 345_600_000 + fl.time_us // 1000  # GPS week 2400, Tuesday 00:00 plus boot time
    stream("GPS", {"Status": 3, "GMS": gms, "GWk": 2400, "NSats": 14, "HDop": 0.7, "Lat": v["Lat"],
                   "Lng": v["Lng"], "Alt": v["AltAMSL"], "Spd": v["Spd"], "GCrs": v["GCrs"], "VZ": v["VD"], "U": 1})
    stream("XKF1", {"Roll": v["Roll"], "Pitch": v["Pitch"], "Yaw": v["Yaw"], "VN": v["VN"], "VE": v["VE"],
                    "VD": v["VD"], "dPD": v["VD"], "PN": v["PN"], "PE": v["PE"], "PD": v["PD"]})
    stream("XKF2", {"VWN": v["VWN"], "VWE": v["VWE"]})
    stream("AOA", {"AOA": v["AOA"], "SSA": v["SSA"]})
    stream("CTUN", {"NavRoll": v["Roll"], "Roll": v["Roll"], "NavPitch": v["Pitch"], "Pitch": v["Pitch"],
                    "As": v["EAS"], "SAs": v["EAS"], "E2T": v["E2T"],
                    "ThO": 100.0 * fl.normalised.get("throttle", 0.0 * v["EAS"])})
    if fl.pwm:
        pwm = {f"C{k}": p for k, p in fl.pwm.items()}
        stream("RCOU", pwm)
        stream("RCIN", pwm | {f"C{k}": p for k, p in fl.rcin.items()})
        norm = fl.normalised
        zero = 0.0 * v["EAS"]
        stream("AETR", {"Ail": 4500.0 * norm.get("da", zero), "Elev": 4500.0 * norm.get("de", zero),
                        "Rudd": 4500.0 * norm.get("dr", zero), "Thr": 100.0 * norm.get("throttle", zero),
                        "SS": 1.0})
    if fl.sidx is not None:  # the card script logs every loop of a pass (state > 0), at the main loop rate
        idx = decimate(fl.time_us, rates.get("SIDX", imu_rate))
        idx = idx[fl.sidx["state"][idx] > 0]
        if idx.size:
            cols = {"Id": "id", "Pass": "pass", "Step": "step", "St": "state", "Defl": "defl", "PWM": "pwm"}
            blocks.append((fl.time_us[idx], _pack(DEFS["SIDX"], idx.size, {
                "TimeUS": fl.time_us[idx], **{k: fl.sidx[v][idx] for k, v in cols.items() if v in fl.sidx}})))
    if fl.sysid is not None:  # AP_SystemID: every loop with ATTITUDE_FAST + MED, every 4th with MED only
        fast = "ATTITUDE_FAST" in setup_bits(rates)
        blocks += _sysid(fl, fl.sysid, imu_rate if fast else imu_rate / 4.0)
    return blocks


def _sysid(fl: Flight, sysid: tuple[np.ndarray, np.ndarray, int], rate: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """SIDS once at the start of the sweep, SIDD at the IMU rate while it runs (ArduPlane SystemID mode);
    ``sysid`` is ``fl.sysid`` (waveform, frequency [Hz], axis number)."""
    targ, freq, axis = sysid
    idx = decimate(fl.time_us, rate)
    idx = idx[freq[idx] > 0]
    if idx.size == 0:
        return []
    t_us = fl.time_us[idx]
    v = fl.values
    sids = _pack(DEFS["SIDS"], 1, {"TimeUS": t_us[:1], "Ax": axis, "Mag": float(np.abs(targ[idx]).max()),
                                   "FSt": float(freq[idx].min()), "FSp": float(freq[idx].max()),
                                   "TFin": 0.0, "TC": (t_us[-1] - t_us[0]) * 1e-6, "TR": 0.0, "TFout": 0.0})
    sidd = _pack(DEFS["SIDD"], idx.size, {
        "TimeUS": t_us, "Time": (t_us - t_us[0]) * 1e-6, "Targ": targ[idx], "F": freq[idx],
        "Gx": np.degrees(v["GyrX"][idx]), "Gy": np.degrees(v["GyrY"][idx]), "Gz": np.degrees(v["GyrZ"][idx]),
        "Ax": v["AccX"][idx], "Ay": v["AccY"][idx], "Az": v["AccZ"][idx]})
    return [(t_us[:1], sids), (t_us, sidd)]


def dataflash_bytes(th: TimeHistory, servos: ServoSet | None, rates: Mapping[str, float] | None = None,
                    omit: Collection[str] = ()) -> bytes:
    """The DataFlash image of a record (see the module docstring for messages and rates).

    ``omit``: message names left out (e.g. ``{"ARSP", "CTUN"}`` for an aircraft without an airspeed sensor).
    """
    r = {**RATES_HZ, **(rates or {})}
    bad = set(omit) - set(DEFS)
    if bad:
        raise InputError(f"cannot omit unknown message(s) {', '.join(sorted(bad))}")
    keep = {DEFS[n].type for n in DEFS if n not in omit} | {128}
    fl = flight_from_record(th, servos)
    fl = replace(fl, params={**setup_params(r), **fl.params})  # LOG_BITMASK, SCHED_LOOP_RATE for these rates
    blocks = [(t, b) for t, b in _blocks(fl, r) if int(b[0, 2]) in keep]
    times = np.concatenate([t for t, _ in blocks])
    lens = np.concatenate([np.full(b.shape[0], b.shape[1], dtype=np.int64) for _, b in blocks])
    order = np.argsort(times, kind="stable")  # stable: within one time stamp, header blocks keep their order
    starts_sorted = np.concatenate(([0], np.cumsum(lens[order])[:-1]))
    starts = np.empty_like(starts_sorted)
    starts[order] = starts_sorted
    out = np.empty(int(lens.sum()), dtype=np.uint8)
    k = 0
    for _, b in blocks:
        n, length = b.shape
        out[starts[k:k + n, None] + np.arange(length)[None, :]] = b
        k += n
    return out.tobytes()


def write_dataflash(th: TimeHistory, path: str | Path, servos: ServoSet | None,
                    rates: Mapping[str, float] | None = None, omit: Collection[str] = ()) -> Path:
    """Write ``th`` as a DataFlash log at ``path`` (atomically)."""
    data = dataflash_bytes(th, servos, rates, omit)
    p = Path(path)
    with atomic_path(p) as tmp:
        tmp.write_bytes(data)
    return p
