"""Speed of the hardware simulator (fogbook.sim).

Workloads
---------
imu_1h_200hz_all_errors   1 h of a full 6-axis IMU at 200 Hz (720 000 samples per axis) with every
                          gyro term (ARW, bias instability, RRW, ramp, quantisation, Markov, sinusoid,
                          bias, scale factor, nonlinearity, temperature) and every accelerometer term,
                          misaligned triads; static truth prebuilt. The peer simulators named in the
                          issue (gnss-ins-sim, pyins' IMU generation) are not timed here, so no
                          comparison with them is claimed.
static_truth_1h_200hz     the static truth (Earth rate and gravity) for the same hour
gyro_error_1h_200hz       one gyro axis, all error terms (simulate_gyro_error)
ship_sway_truth_10min     ship-sway truth, 10 min at 200 Hz (Gauss-Legendre quadrature)
driven_truth_10min        driven trajectory (accelerate, cruise, turns, climb), 10 min at 200 Hz, position by DOP853
closed_loop_5000          nonlinear digital closed-loop FOG, 5000 loop periods (Python loop)
explorer_update           notebook-01 slider update (1000 s record at dt = 0.1 s, Allan curve, artists in place)
explorer_update_dt_10ms   the same at the slider's finest sampling (dt = 0.01 s, 100 000 samples)
explorer_update_and_png   one slider frame as the widget makes it: update plus one Agg draw and PNG encode
optical_errors            FogDesign.optical_errors() (Rayleigh, Kerr, polarisation, 1/f) and fog_spec()
"""
import math

import numpy as np

_STATE: dict[str, object] = {}


def SETUP():
    import fogbook.sim as sim

    gyro = sim.FogSpec(arw_deg_sqrt_h=0.005, bias_instability_deg_h=0.003, rrw_deg_h_sqrt_h=5e-4, ramp_deg_h2=1e-3,
                       quant_arcsec=0.05, markov_sigma_deg_h=0.01, markov_tc_s=100.0, sine_amp_deg_h=0.01,
                       sine_freq_hz=0.2, bias_deg_h=0.02, scale_factor_ppm=10.0, nonlinearity_ppm=5.0,
                       temp_coeff_deg_h_per_degC=1e-3)
    accel = sim.AccelSpec(bias_ug=50.0, vrw_ug_sqrt_hz=20.0, bias_instability_ug=5.0, scale_factor_ppm=50.0,
                          k2_ug_per_g2=10.0, temp_coeff_ug_per_degC=2.0, quant_m_s=1e-5)
    m = sim.misalignment_matrix(1e-4, -2e-4, 5e-5, 1e-4, -1e-4, 3e-5)
    _STATE["imu"] = sim.Imu(gyro, accel, m, m)
    _STATE["gyro"] = gyro
    _STATE["truth"] = sim.static(3600.0, 200.0, math.radians(40.0), euler=(0.01, -0.02, 0.5))
    _STATE["temperature"] = 20.0 + 5.0 * np.sin(np.linspace(0.0, math.pi, 720_000))
    _STATE["loop"] = sim.ClosedLoopFog()
    import matplotlib

    matplotlib.use("Agg")
    from fogbook.viz.fog_explorer import AllanExplorer

    _STATE["explorer"] = AllanExplorer(duration=1000.0, seed=1)
    _STATE["design"] = sim.FogDesign()


def _imu():
    _STATE["imu"].measure(_STATE["truth"], rng=1, temperature=_STATE["temperature"])


def _static():
    from fogbook.sim import static

    static(3600.0, 200.0, math.radians(40.0), euler=(0.01, -0.02, 0.5))


def _gyro():
    from fogbook.sim import simulate_gyro_error

    simulate_gyro_error(_STATE["gyro"], 720_000, 200.0, rng=2)


def _ship():
    from fogbook.sim import ship_sway

    ship_sway(600.0, 200.0, math.radians(40.0), amplitude=np.radians([3.0, 5.0, 2.0]), heave_amplitude=1.0)


def _driven():
    from fogbook.sim import Segment as S, driven

    segs = [S.accelerate(30.0, 20.0), S.cruise(200.0), S.turn(20.0, math.pi / 2), S.climb(60.0, 50.0),
            S.cruise(200.0), S.turn(20.0, -math.pi / 2), S.accelerate(70.0, -20.0)]
    driven(segs, 200.0, math.radians(40.0))


def _loop():
    _STATE["loop"].simulate(np.full(5000, 1e-3))


def _explorer():
    _STATE["explorer"].update(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.01, dt_s=0.1)


def _explorer_fine():
    _STATE["explorer"].update(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.01, dt_s=0.01)


def _explorer_png():
    _STATE["explorer"].update(arw_deg_sqrt_h=0.01, bias_instability_deg_h=0.01, dt_s=0.1)
    _STATE["explorer"].render_png()


def _optical():
    _STATE["design"].fog_spec()


BENCHMARKS = {
    "imu_1h_200hz_all_errors": _imu,
    "static_truth_1h_200hz": _static,
    "gyro_error_1h_200hz": _gyro,
    "ship_sway_truth_10min": _ship,
    "driven_truth_10min": _driven,
    "closed_loop_5000": _loop,
    "explorer_update": _explorer,
    "explorer_update_dt_10ms": _explorer_fine,
    "explorer_update_and_png": _explorer_png,
    "optical_errors": _optical,
}
