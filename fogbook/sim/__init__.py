"""Hardware simulator: FOG physics and error terms, accelerometers, the IMU triad, the motions it
sits on (with exact truth), turntable positions and a GNSS receiver (Book §1.1, §1.2.2, §6.2).

Heavy dependencies (scipy.signal, python-control) are imported inside the functions that need
them; importing :mod:`fogbook.sim` only loads numpy.
"""
from .errors import (
    BI_FLAT_FACTOR,
    FogSpec,
    allan_closed_form,
    apply_gyro_errors,
    bias_instability_flatness,
    simulate_gyro_error,
)

__all__ = [
    "BI_FLAT_FACTOR",
    "FogSpec",
    "allan_closed_form",
    "apply_gyro_errors",
    "bias_instability_flatness",
    "simulate_gyro_error",
]
from .imu import AccelSpec, Imu, ImuData, field_in_body, misalignment_matrix, simulate_accel_error
from .motion import (MotionTruth, Segment, coning_motion, driven, moored_ship, ship_sway, static, turntable,
                     vehicle_sway)

__all__ += [
    "AccelSpec", "Imu", "ImuData", "field_in_body", "misalignment_matrix", "simulate_accel_error",
    "MotionTruth", "Segment", "coning_motion", "driven", "moored_ship", "ship_sway", "static", "turntable",
    "vehicle_sway",
]
from .fog import ClosedLoopFog, FogDesign
from .gnss import GnssData, GnssFault, GnssReceiver
from .stress import StressRecord, StressSpec, acceleration_factor, simulate_stress_test

__all__ += [
    "ClosedLoopFog", "FogDesign", "GnssData", "GnssFault", "GnssReceiver",
    "StressRecord", "StressSpec", "acceleration_factor", "simulate_stress_test",
]
from .thermal import ThermalProfile, ThermalRecord, ThermalSpec, ramp_soak_profile, simulate_thermal_test

__all__ += ["ThermalProfile", "ThermalRecord", "ThermalSpec", "ramp_soak_profile", "simulate_thermal_test"]
