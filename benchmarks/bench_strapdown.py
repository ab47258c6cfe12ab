"""Speed of the strapdown navigation core, the error-model Monte Carlo and INS/GNSS (fogbook.strapdown etc.).

The figures are not typed here: ``python benchmarks/run.py --only strapdown`` writes them, with the
machine, date, repeats, medians and paired ratios, to ``benchmarks/results/strapdown.json``.

Workloads
---------
The data are 1 h of 200 Hz increments (720 000 samples) from a swaying ship at 34 deg latitude
(pitch/roll/yaw sway 5/3/2 deg at 8/10/12 s periods, a 0.005 deg/sqrt(h), 0.02 deg/h gyro and a
50 ug, 20 ug/sqrt(Hz) accelerometer), navigated with the free vertical channel.

strapdown_1h_200Hz_n1        headline, equal cycles: ``navigate(..., n_samples=1)``, 720 000 attitude /
                             velocity / position cycles, against the peer's 719 999 (pyins uses the
                             first sample as its "before" sample)
strapdown_1h_200Hz_n1_prev   the same with ``previous=True``: the one-plus-previous coning and sculling
                             terms, the correction pyins applies (the closest algorithm match)
strapdown_1h_200Hz_n1_euler  the headline plus ``NavResult.euler`` (Euler angles of every cycle, as
                             pyins outputs them), against the same peer run
strapdown_1h_200Hz_n1_integrator  the headline against pyins' ``Integrator`` alone on increments it
                             prepared beforehand (the peer then does less than fogbook: no coning /
                             sculling from the raw samples, no input DataFrame)
strapdown_1h_200Hz           second row: the default 2-sample cycle (360 000 cycles, half the updates
                             of the peer run, so no ratio is formed)
monte_carlo_100x1h           100 runs x 1 h of 1 Hz static navigation with sensor errors (fogbook.studies.ins_errors:
                             the simulator's Imu corrupts each run), all navigated at once
ins_gnss_10min               loosely coupled INS/GNSS, 10 min at 100 Hz with 1 Hz position+velocity fixes
drive_60s_100Hz              navigate on a 60 s drive (accelerate, turn, climb) at 100 Hz, 3 000 cycles
reference_60s_100Hz          navigate_reference (the plain per-cycle loop) on the same drive: the price of
                             reading the equations as written (it is not meant to be fast)

What each side computes (both output every cycle)
-------------------------------------------------
fogbook ``navigate``: ENU frame; quaternion attitude; coning none for one sample per cycle (the
one-plus-previous term with ``previous=True``), sculling likewise, rotation compensation to third order
(1/2 dth x dV + 1/6 dth x (dth x dV)); Earth rate and transport rate; WGS-84 normal gravity (Somigliana,
second order in height); Coriolis; frame, gravity and Coriolis terms at the interval mid-point, the
implicit trapezoidal scheme solved to 1e-9 m/s; position by the trapezoid rule. Output: q_bn, ENU
velocity and lat/lon/height as numpy arrays at all 720 001 nodes (Euler angles only on request).

pyins (``pyins.strapdown``, installed from the public nmayorov/pyins source; numba inside, pandas
around it): ``compute_increments_from_imu(..., "increment")`` forms the one-plus-previous coning
(dth_{k-1} x dth_k / 12) and sculling terms and the 1/2 dth x dV rotation term from a DataFrame of the
samples; ``Integrator.integrate``: NED frame; direction-cosine attitude; Earth rate and transport rate;
Somigliana normal gravity, first order in height (1 - 2 h / a); Coriolis; an explicit update (Coriolis
and frame-rate terms of the velocity update from the start of the interval, gravity at a mid-height
estimate, position and navigation-frame rotation from the mean velocity). Output: a DataFrame of
lat/lon/alt, VN/VE/VD and roll/pitch/heading for every cycle.

PEERS: pyins for the ``strapdown_1h_200Hz_n1*`` rows when installed; the runner reports
"not installed" otherwise (pyins is not on PyPI: fetch its public source and ``pip install`` the
checkout). The runner times fogbook and the peer in alternation and quotes the median of the
per-pair ratios.
"""
import numpy as np

_STATE = {}


def SETUP():
    from fogbook import sim
    from fogbook.integration import IntegrationConfig
    from fogbook.units import DEG, to_si

    lat = 34 * DEG
    ship = sim.ship_sway(3600.0, 200.0, lat, amplitude=(5 * DEG, 3 * DEG, 2 * DEG), period=(8.0, 10.0, 12.0))
    data = sim.Imu(gyro=sim.FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.02),
                   accel=sim.AccelSpec(bias_ug=50, vrw_ug_sqrt_hz=20)).measure(ship, rng=1)
    static = sim.static(3600.0, 1.0, lat)
    segs = [sim.Segment.accelerate(30, 15), sim.Segment.cruise(200), sim.Segment.turn(30, 1.5),
            sim.Segment.cruise(340)]
    car = sim.driven(segs, 100.0, lat)
    car_imu = sim.Imu(gyro=sim.FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.05),
                      accel=sim.AccelSpec(bias_ug=100, vrw_ug_sqrt_hz=20)).measure(car, rng=2)
    drive = sim.driven([sim.Segment.accelerate(20, 15), sim.Segment.turn(20, np.pi / 2), sim.Segment.climb(20, 30)],
                       100.0, lat)
    car_gyro = sim.FogSpec(arw_deg_sqrt_h=0.005, bias_deg_h=0.05)
    car_accel = sim.AccelSpec(bias_ug=100, vrw_ug_sqrt_hz=20)
    _STATE.update(
        ship=ship, data=data, static=static, car=car, car_imu=car_imu, drive=drive,
        gnss=sim.GnssReceiver().measure(car, rng=3),
        gyro=sim.FogSpec(bias_deg_h=0.02, arw_deg_sqrt_h=0.01), accel=sim.AccelSpec(bias_ug=100),
        att0=to_si(20, "arcsec"),
        cfg=IntegrationConfig.from_specs(car_gyro, car_accel, measure="posvel"),
    )


def _strapdown(n_samples, previous=False, euler=False):
    from fogbook.strapdown import navigate

    s, d = _STATE["ship"], _STATE["data"]
    res = navigate(d.dtheta, d.dv, d.dt, att0=s.q_bn[0], vel0=s.vel_n[0], pos0=s.pos[0], n_samples=n_samples,
                   previous=previous)
    if euler:
        res.euler


def _monte_carlo():
    from fogbook.studies.ins_errors import monte_carlo

    monte_carlo(_STATE["static"], _STATE["gyro"], _STATE["accel"], 100, rng=0, att0=_STATE["att0"])


def _drive(reference: bool):
    from fogbook.strapdown import navigate, navigate_reference

    d = _STATE["drive"]
    (navigate_reference if reference else navigate)(d.dtheta, d.dv, d.dt, att0=d.q_bn[0], vel0=d.vel_n[0],
                                                    pos0=d.pos[0])


def _ins_gnss():
    from fogbook.integration import loosely_coupled

    c = _STATE["car"]
    loosely_coupled(_STATE["car_imu"], _STATE["gnss"], c.q_bn[0], c.vel_n[0], c.pos[0], _STATE["cfg"])


def _pyins_start():
    """pyins' initial position-velocity-attitude (degrees, NED) at the ship's first node."""
    import pandas as pd
    from fogbook.units import from_si

    s = _STATE["ship"]
    e = from_si(s.euler[0], "deg")
    lat, lon = from_si(s.pos[0, :2], "deg")
    return pd.Series({"lat": lat, "lon": lon, "alt": s.pos[0, 2], "VN": s.vel_n[0, 1], "VE": s.vel_n[0, 0],
                      "VD": -s.vel_n[0, 2], "roll": e[1], "pitch": e[0], "heading": -e[2]}, name=0.0)


def _pyins_increments():
    import pandas as pd
    from pyins import strapdown

    d = _STATE["data"]
    imu = pd.DataFrame(np.hstack([d.dtheta, d.dv]), index=d.t[1:],
                       columns=["gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"])
    return strapdown.compute_increments_from_imu(imu, "increment")


def _pyins_strapdown():
    """pyins from the same raw increments: input DataFrame, coning/sculling increments, integration."""
    from pyins import strapdown

    strapdown.Integrator(_pyins_start()).integrate(_pyins_increments())


def _pyins_integrator():
    """pyins' Integrator alone, on increments prepared once beforehand."""
    from pyins import strapdown

    if "pyins_increments" not in _STATE:
        _STATE["pyins_increments"] = _pyins_increments()
    strapdown.Integrator(_pyins_start()).integrate(_STATE["pyins_increments"])


BENCHMARKS = {
    "strapdown_1h_200Hz_n1": lambda: _strapdown(1),
    "strapdown_1h_200Hz_n1_prev": lambda: _strapdown(1, previous=True),
    "strapdown_1h_200Hz_n1_euler": lambda: _strapdown(1, euler=True),
    "strapdown_1h_200Hz_n1_integrator": lambda: _strapdown(1),
    "strapdown_1h_200Hz": lambda: _strapdown(2),
    "monte_carlo_100x1h": _monte_carlo,
    "ins_gnss_10min": _ins_gnss,
    "drive_60s_100Hz": lambda: _drive(False),
    "reference_60s_100Hz": lambda: _drive(True),
}

PEERS = {
    "strapdown_1h_200Hz_n1": _pyins_strapdown,
    "strapdown_1h_200Hz_n1_prev": _pyins_strapdown,
    "strapdown_1h_200Hz_n1_euler": _pyins_strapdown,
    "strapdown_1h_200Hz_n1_integrator": _pyins_integrator,
}

#: what each timed call does, written next to its figures in the results file
DESCRIPTIONS = {
    "strapdown_1h_200Hz_n1": "fogbook navigate n_samples=1: 720000 cycles; pyins compute_increments_from_imu + "
                             "Integrator.integrate: 719999 cycles; both output every cycle",
    "strapdown_1h_200Hz_n1_prev": "as strapdown_1h_200Hz_n1 with previous=True (one-plus-previous coning/sculling, "
                                  "as pyins applies)",
    "strapdown_1h_200Hz_n1_euler": "as strapdown_1h_200Hz_n1 plus NavResult.euler for every cycle",
    "strapdown_1h_200Hz_n1_integrator": "fogbook navigate n_samples=1 from raw increments against pyins "
                                        "Integrator.integrate alone on increments prepared beforehand",
    "strapdown_1h_200Hz": "fogbook navigate n_samples=2: 360000 cycles (no peer: unequal cycles)",
}
