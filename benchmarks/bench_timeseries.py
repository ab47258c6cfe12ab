"""Speed of the ARMA autocovariance (fogbook.timeseries.arma_acf) and of the AR-plus-white Whittle fit
(fogbook.denoise.fit_ar_plus_noise) on a simulated FOG record (Book §1.3-1.4).

``arma_acf`` solves the Brockwell-Davis linear system for the first max(p, q) + 1 lags and recurses for
the rest, so its cost no longer depends on how close the AR roots are to the unit circle (the old
psi-truncation asked for 40-216 GiB near a unit root), which made ``fit_ar_plus_noise`` slow on a
bias-instability record; the target now is < 0.1 s for 1 500 samples (figures: the results file
``benchmarks/results/timeseries.json`` that ``benchmarks/run.py`` writes).
statsmodels' ``arma_acovf`` is the peer for the autocovariance (same keys in PEERS).

Run ``python benchmarks/run.py --only timeseries``, or this file directly for a quick best-of-5.
"""
from __future__ import annotations

import time

import numpy as np

from fogbook.denoise import fit_ar_plus_noise
from fogbook.sim.errors import FogSpec, simulate_gyro_error
from fogbook.timeseries import arma_acf

N_FOG = 1500
_DATA: dict[str, object] = {}

# ARMA(4, 3) with roots of modulus 1.1-1.6, and an AR(1) one part in 1e4 from the unit root
_AR4 = -np.real(np.poly(1.0 / np.array([1.1 * np.exp(0.4j), 1.1 * np.exp(-0.4j), 1.6, -1.3])))[1:]
_MA3 = np.array([0.4, -0.2, 0.1])


def SETUP() -> None:
    """Simulated static FOG records (rad/s): N = 0.005 deg/sqrt(h), B = 0.05 deg/h, 1 Hz, 1 500 s.
    Seed 1 is the record whose fit used to ask for ~2 GiB (phi within 1e-8 of 1)."""
    spec = FogSpec(arw_deg_sqrt_h=0.005, bias_instability_deg_h=0.05)
    _DATA["fog"] = [simulate_gyro_error(spec, N_FOG, 1.0, rng=seed) for seed in range(4)]


def _fit_fog(p: int) -> None:
    for z in _DATA["fog"]:
        fit_ar_plus_noise(z, p)


def fit_ar_plus_noise_fog_p1() -> None:
    """Four 1 500-sample records, AR(1) + white (divide the time by 4 for one fit)."""
    _fit_fog(1)


def fit_ar_plus_noise_fog_p2() -> None:
    """Four 1 500-sample records, AR(2) + white (divide the time by 4 for one fit)."""
    _fit_fog(2)


def acf_arma43_1000() -> None:
    arma_acf(_AR4, _MA3, 1.0, 1000)


def acf_ar1_near_unit_1e5() -> None:
    arma_acf([0.9999], [], 1.0, 100_000)


def _peer_arma43_1000() -> None:
    from statsmodels.tsa.arima_process import arma_acovf  # lazy: optional peer, 1 s import

    arma_acovf(np.r_[1.0, -_AR4], np.r_[1.0, _MA3], nobs=1001, sigma2=1.0)


def _peer_ar1_near_unit_1e5() -> None:
    from statsmodels.tsa.arima_process import arma_acovf  # lazy: optional peer, 1 s import

    arma_acovf([1.0, -0.9999], [1.0], nobs=100_001, sigma2=1.0)


BENCHMARKS = {
    "fit_ar_plus_noise, 4 x 1500-sample FOG records, p=1": fit_ar_plus_noise_fog_p1,
    "fit_ar_plus_noise, 4 x 1500-sample FOG records, p=2": fit_ar_plus_noise_fog_p2,
    "arma_acf ARMA(4,3), 1000 lags": acf_arma43_1000,
    "arma_acf AR(1) phi=0.9999, 1e5 lags": acf_ar1_near_unit_1e5,
}

PEERS = {
    "arma_acf ARMA(4,3), 1000 lags": _peer_arma43_1000,
    "arma_acf AR(1) phi=0.9999, 1e5 lags": _peer_ar1_near_unit_1e5,
}


def _best_of(fn, repeats: int = 5) -> float:
    fn()
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


if __name__ == "__main__":
    SETUP()
    for name, fn in BENCHMARKS.items():
        line = f"{name:55s} {_best_of(fn) * 1e3:9.2f} ms"
        if name in PEERS:
            line += f"   statsmodels {_best_of(PEERS[name]) * 1e3:9.2f} ms"
        print(line)
    for p in (1, 2):
        per_record = [_best_of(lambda z=z: fit_ar_plus_noise(z, p), 3) for z in _DATA["fog"]]
        print(f"one {N_FOG}-sample fit, p={p}: slowest record {max(per_record) * 1e3:.1f} ms, "
              f"median {np.median(per_record) * 1e3:.1f} ms (target < 100 ms)")
