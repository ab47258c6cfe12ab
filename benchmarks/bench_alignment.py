"""Speed of the chapter-3/5 alignment methods and the sway explorer (fogbook.alignment).

Workloads
---------
static_300s              static_align on 300 s at 100 Hz (30 000 samples, 10-s history)
sway_comp_300s           sway_compensated_align on the same record (30 estimates over growing windows)
inertial_wahba_300s      inertial_frame_align, Wahba fit, 2-sample coning, 5-s history
fine_kalman_240s         fine_align, 240 one-second filter steps (12 states, Van Loan per step)
self_align_300s          self_align: 60 s inertial-frame coarse + 240 s Kalman fine
real_record_methods      every method on the first 300 s of data/psins/lasergyro.imu
explorer_update          AlignmentExplorer.update at a cached amplitude (three methods, artists moved)
explorer_update_png      the same plus the PNG one slider move pushes to the widget
vehicle_sway_steps_300s  vehicle_sway with two settling steps, 300 s at 100 Hz (exact truth, breaks split)
settling_step_study      StepStudy of notebook 07: two 300-s records at 20 Hz, three methods on four windows
gyro_model_nav_one_run   studies.integration: one 600-s drive at 10 Hz, two truths x two filter models
moored_ship_480s         sim.moored_ship, the 6-DOF ship of notebook 09 (480 s at 25 Hz, exact truth)
robust_coarse_120s       inertial_frame_align on it: position vectors, offset, 10-s low-pass (120 s)
fine_batch_16x360s       fine_align_batch, 16 runs x 360 one-second steps, 21 states (lever arm, oscillator)
"""
import numpy as np

_STATE = {}


def SETUP():
    import matplotlib

    matplotlib.use("Agg")
    from fogbook import alignment as al
    from fogbook.data import find_psins_file, read_psins_imu
    from fogbook.rotation import dcm_from_euler
    from fogbook.sim import AccelSpec, FogSpec, Imu, vehicle_sway
    from fogbook.studies import alignment as study
    from fogbook.studies import integration as nav_study
    from fogbook.viz.alignment import AlignmentExplorer

    tr = vehicle_sway(300.0, 100.0, np.deg2rad(34.0), euler0=(0.01, -0.02, 0.7), rng=1)
    d = Imu(gyro=FogSpec(bias_deg_h=0.01, arw_deg_sqrt_h=0.002), accel=AccelSpec(bias_ug=50.0)).measure(tr, rng=1)
    ship = study.six_dof_ship(480.0, 25.0)
    imu16 = Imu(gyro=FogSpec(bias_deg_h=0.01, arw_deg_sqrt_h=0.005), accel=AccelSpec(vrw_ug_sqrt_hz=10.0))
    ds = [imu16.measure(ship, rng=s) for s in range(16)]
    ex = AlignmentExplorer()
    ex.update(amplitude_deg=3.0, align_time_s=200.0)
    _STATE.update(al=al, study=study, nav_study=nav_study, vehicle_sway=vehicle_sway, d=d, lat=np.deg2rad(34.0),
                  C0=dcm_from_euler((0.01, -0.02, 0.7)), real=read_psins_imu(find_psins_file()), explorer=ex,
                  ship=ship, ship_th=np.stack([d.dtheta[3000:] for d in ds]),
                  ship_dv=np.stack([d.dv[3000:] for d in ds]))


def _args():
    d = _STATE["d"]
    return d.dtheta, d.dv, d.dt, _STATE["lat"]


def _static():
    _STATE["al"].static_align(*_args(), check_motion=False)


def _sway():
    _STATE["al"].sway_compensated_align(*_args())


def _inertial():
    _STATE["al"].inertial_frame_align(*_args(), fit="wahba")


def _fine():
    th, dv, dt, lat = _args()
    _STATE["al"].fine_align(th[6000:], dv[6000:], dt, lat, _STATE["C0"])


def _self():
    _STATE["al"].self_align(*_args())


def _real():
    _STATE["study"].real_record_alignment(_STATE["real"])


def _explorer():
    _STATE["explorer"].update(amplitude_deg=3.0, align_time_s=150.0)


def _explorer_png():
    _STATE["explorer"].update(amplitude_deg=3.0, align_time_s=250.0)
    _STATE["explorer"].render_png()


def _steps_truth():
    _STATE["vehicle_sway"](300.0, 100.0, _STATE["lat"], rng=1,
                           steps=[(60.0, 2.0, 2e-3, 1e-3), (150.3, 1.5, -1e-3, 0.0)])


def _step_study():
    _STATE["study"].settling_step_study()


def _nav_study():
    _STATE["nav_study"].gyro_model_navigation_study(n_runs=1, sigma_deg_h=2.0, tc_s=100.0, outage=(400.0, 520.0),
                                                    fs=10.0, rng=0)


def _moored():
    _STATE["study"].six_dof_ship(480.0, 25.0)


def _robust_coarse():
    s = _STATE["ship"]
    _STATE["al"].inertial_frame_align(s.dtheta[:3000], s.dv[:3000], s.dt, _STATE["lat"], history_step=120.0,
                                      **_STATE["study"].ROBUST_COARSE)


def _fine_batch():
    al, s = _STATE["al"], _STATE["ship"]
    al.fine_align_batch(_STATE["ship_th"], _STATE["ship_dv"], s.dt, _STATE["lat"], _STATE["C0"], vel_noise=1e-3,
                        estimate_lever_arm=True, disturbance=al.VelocityDisturbance(9.0, 0.2))


BENCHMARKS = {
    "static_300s": _static,
    "sway_comp_300s": _sway,
    "inertial_wahba_300s": _inertial,
    "fine_kalman_240s": _fine,
    "self_align_300s": _self,
    "real_record_methods": _real,
    "explorer_update": _explorer,
    "explorer_update_png": _explorer_png,
    "vehicle_sway_steps_300s": _steps_truth,
    "settling_step_study": _step_study,
    "gyro_model_nav_one_run": _nav_study,
    "moored_ship_480s": _moored,
    "robust_coarse_120s": _robust_coarse,
    "fine_batch_16x360s": _fine_batch,
}
