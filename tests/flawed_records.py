"""Records as they come off a test bench, with their flaws, for the record-check tests (issue 22).

A MEMS-grade IMU at rest, made by fogbook's simulator with known noise (``sim.FogSpec`` N = 0.3
deg/sqrt(h), B = 5 deg/h; ``sim.AccelSpec`` 100 ug/sqrt(Hz), B = 30 ug), written the way loggers write
it: a time column, gyros in deg/s, accelerometers in g. Each flaw is added to a copy, at a known place:
a gap in the time stamps, a wrongly declared rate or unit, a knock that drives the gyros into their
output range, a step in the mean, a dead channel, scattered outliers, a sensor filter.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fogbook.data import CsvRecord
from fogbook.sim import AccelSpec, FogSpec, Imu, static
from fogbook.units import DEG, UNITS

FS = 100.0
GYRO = FogSpec(arw_deg_sqrt_h=0.3, bias_instability_deg_h=5.0, bias_deg_h=200.0, bi_tau_min_s=1.0, bi_tau_max_s=1e4)
ACCEL = AccelSpec(vrw_ug_sqrt_hz=100.0, bias_instability_ug=30.0, bias_ug=2000.0)
NAMES = ("gx", "gy", "gz", "ax", "ay", "az")
#: the generating value of every term in the report's datasheet units (0: a term the simulation lacks)
TRUE = {"rate of turn": {"Q": 0.0, "N": GYRO.arw_deg_sqrt_h, "B": GYRO.bias_instability_deg_h, "K": 0.0, "R": 0.0},
        "specific force": {"Q": 0.0, "N": ACCEL.vrw_ug_sqrt_hz * UNITS["ug/sqrt(Hz)"] / UNITS["m/s/sqrt(h)"],
                           "B": ACCEL.bias_instability_ug, "K": 0.0, "R": 0.0}}
#: per-sample standard deviation of the gyro's white noise (deg/s): N sqrt(fs), N in deg/sqrt(s)
GYRO_SIGMA = GYRO.arw_deg_sqrt_h / 60.0 * math.sqrt(FS)


@dataclass(frozen=True)
class Bench:
    """A bench record as written: ``t`` (s), ``gyro`` (n, 3) deg/s, ``accel`` (n, 3) g."""

    t: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray

    @property
    def n(self) -> int:
        return self.t.size


@functools.lru_cache(maxsize=4)
def bench(duration_s: float = 2000.0, seed: int = 1) -> Bench:
    """The clean record: level-ish IMU at rest at 34 deg N, yaw 0.5 rad, 100 Hz."""
    truth = static(duration_s, FS, 34.0 * DEG, euler=(0.01, -0.02, 0.5))
    out = Imu(GYRO, ACCEL).measure(truth, rng=seed)
    return Bench(t=truth.t[1:].copy(), gyro=out.rates / UNITS["deg/s"], accel=out.specific_force / UNITS["g"])


def record(b: Bench, *, fs: float | None = FS, gyro_unit: str = "deg/s", accel_unit: str = "g") -> CsvRecord:
    """The record as ``read_imu_csv`` returns it, with the units and rate declared (rightly or not)."""
    data = np.column_stack([b.gyro * UNITS[gyro_unit], b.accel * UNITS[accel_unit]])
    return CsvRecord(rates=data, fs=FS if fs is None else fs, names=NAMES, unit=None, t=b.t,
                     units=("rad/s",) * 3 + ("m/s^2",) * 3, kinds=("gyro",) * 3 + ("accel",) * 3,
                     declared_units=(gyro_unit,) * 3 + (accel_unit,) * 3, time_name="t_s", fs_declared=fs)


def with_gap(b: Bench, start_s: float = 1000.0, length_s: float = 60.0) -> tuple[Bench, int]:
    """``length_s`` of rows missing from ``start_s``; also the index of the first sample after the gap."""
    keep = ~((b.t > start_s) & (b.t <= start_s + length_s))
    first_after = int(np.argmax(b.t[keep] > start_s))
    return Bench(b.t[keep], b.gyro[keep], b.accel[keep]), first_after


KNOCK_S = (700.0, 701.0)
CLIP_DEG_S = 20.0


def with_knock(b: Bench) -> Bench:
    """A 1 s half-sine knock (50 deg/s peak on x) on the gyros, clipped at their +-20 deg/s output range."""
    g = b.gyro.copy()
    k = (b.t >= KNOCK_S[0]) & (b.t < KNOCK_S[1])
    g[k] += 50.0 * np.sin(np.pi * (b.t[k] - KNOCK_S[0]) / (KNOCK_S[1] - KNOCK_S[0]))[:, None] * np.array([1.0, -0.5, 0.3])
    return replace(b, gyro=np.clip(g, -CLIP_DEG_S, CLIP_DEG_S))


STEP_S = 1200.0
STEP_DEG_S = 0.05


def with_step(b: Bench) -> Bench:
    """A bias step of 0.05 deg/s (180 deg/h) on gy at t = 1200 s."""
    g = b.gyro.copy()
    g[b.t >= STEP_S, 1] += STEP_DEG_S
    return replace(b, gyro=g)


def with_dead(b: Bench) -> Bench:
    """gz reads 0 throughout."""
    g = b.gyro.copy()
    g[:, 2] = 0.0
    return replace(b, gyro=g)


def contaminated(b: Bench, fraction: float = 0.05, seed: int = 5) -> tuple[Bench, np.ndarray]:
    """``fraction`` of gx's samples pushed 6-16 standard deviations away (beyond 6 sigma); also their indices."""
    rng = np.random.default_rng(seed)
    g = b.gyro.copy()
    hit = np.flatnonzero(rng.random(b.n) < fraction)
    g[hit, 0] += rng.choice([-1.0, 1.0], hit.size) * rng.uniform(6.0, 16.0, hit.size) * GYRO_SIGMA
    return replace(b, gyro=g), hit


def filtered(b: Bench, cutoff_hz: float = 10.0) -> Bench:
    """The gyros through a second-order Butterworth low-pass (a MEMS's digital filter), unit gain at DC."""
    from scipy.signal import butter, lfilter  # lazy: scipy.signal is heavy and only these tests need it
    num, den = butter(2, cutoff_hz / (FS / 2))
    mean = b.gyro.mean(axis=0)
    return replace(b, gyro=lfilter(num, den, b.gyro - mean, axis=0) + mean)


def write_csv(path: Path, b: Bench, *, delimiter: str = ",", decimal: str = ".", names=("t_s",) + NAMES,
              iso_column: bool = False) -> Path:
    """The record as a logger writes it: header, time column (s, 2 decimals), 7 significant digits."""
    rows = np.column_stack([b.t, b.gyro, b.accel])
    lines = []
    header = ([] if not iso_column else ["utc"]) + list(names)
    lines.append(delimiter.join(header))
    for i, row in enumerate(rows):
        cells = [f"{row[0]:.2f}"] + [f"{v:.7g}" for v in row[1:]]
        if decimal != ".":
            cells = [c.replace(".", decimal) for c in cells]
        if iso_column:
            cells = [f"2026-12-24T10:{int(row[0]) // 60 % 60:02d}:{row[0] % 60:05.2f}"] + cells
        lines.append(delimiter.join(cells))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def uncovered(report, names=None, terms="QNBKR") -> list:
    """Terms of the report's axes whose interval does not hold the generating value (empty: all hold).

    Upper limits and dropped terms have the interval (0, high): they hold a value up to ``high``."""
    bad = []
    for axis in report.axes:
        if names is not None and axis.name not in names:
            continue
        for k, true in TRUE[axis.quantity].items():
            if k not in terms:
                continue
            lo, hi = axis.fit[k].interval_datasheet
            if not lo <= true <= hi:
                bad.append((axis.name, k, true, axis.fit[k].value_datasheet, lo, hi))
    return bad
