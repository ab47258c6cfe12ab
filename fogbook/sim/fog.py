"""The fibre-optic gyro from its optical design, and its digital closed loop (Book §1.1).

Optical path (Book §1.1.1)
--------------------------
A rotation rate Omega about the coil axis gives the two counter-propagating waves the Sagnac
phase difference

    dphi = K_s Omega,   K_s = 2 pi L D / (lambda c)       (rad of phase per rad/s),

with fibre length L, coil diameter D, mean source wavelength lambda, c the speed of light in
vacuum. With a square-wave bias modulation of +-phi_b the detector sees
P(t) = (P_d/2) (1 + cos(dphi +- phi_b)), P_d = P_source 10^(-loss_dB/10) the power that
returns to the detector at zero phase. Demodulation gives the slope
G = R P_d sin(phi_b) / 2 (A per rad of phase) around the mean current I = R P_d (1 + cos phi_b)/2.

Noise limits (one-sided current PSDs S_i, converted to the IEEE angle random walk
N = sqrt(S_i / 2) / (G K_s), because the book's S_Omega(f) = N^2 of eq. 1-3 is two-sided):

* shot noise S_i = 2 q I, the fundamental limit of §1.1.1 item 2;
* relative intensity noise of the broadband source S_i = I^2 RIN, with RIN ~ 1/delta_nu
  (delta_nu = c delta_lambda / lambda^2, the source bandwidth) unless given;
* detector / preamplifier current noise S_i = i_n^2.

Optical non-reciprocities (Book §1.1.1 items 3-4, §1.1.2 item 1)
-----------------------------------------------------------------
Standard first-order models (Lefèvre, *The Fiber-Optic Gyroscope*, ch. 4-6): they give the scaling
laws and orders of magnitude a designer reasons with, not a device-level simulation. Each is
turned into a term of the gyro's error spec (:meth:`FogDesign.optical_errors`,
:meth:`FogDesign.fog_spec`):

* **Rayleigh backscatter** (瑞利后向散射). A fraction b = alpha_R S per metre of the light is
  scattered and recaptured backwards (alpha_R the Rayleigh attenuation, S the recapture factor).
  Only scatter from a fibre section as long as the source coherence length L_c can interfere
  coherently with the primary wave, so the rms phase error is phi_R = sqrt(b min(L_c, L)), with
  L_c = lambda^2 / (n_g delta_lambda) for a broadband source. The error wanders with the
  environment at a bandwidth f_bs (the book: hundreds of Hz), i.e. a first-order Markov rate error
  of rms phi_R/K_s and correlation time T = 1/(2 pi f_bs); averaged over tau >> T it is white,
  with the ARW N_R = (phi_R / K_s) sqrt(2 T) (its PSD at f = 0). The book's second cure, a phase
  modulation at the coil end that cancels the two backscattered waves, is not modelled.
* **Kerr effect** (克尔效应). Self- and cross-phase modulation weigh the two waves' intensities
  1 : 2, so unequal powers P_cw != P_ccw leave the non-reciprocal phase
  dphi_K = (2 pi/lambda) (n_2/A_eff) L (P_cw - P_ccw) (<I^2>/<I>^2 - 2).
  The factor vanishes for a thermal (broadband) source, <I^2> = 2 <I>^2, and for a constant-intensity
  source switched by a 50 % duty square wave (<I^2>/<I>^2 = 1/duty); P_cw - P_ccw = (2 kappa - 1) P_coil
  for a splitter sending the fraction kappa clockwise (``split_ratio``).
* **Polarisation non-reciprocity** (偏振非互易性). Light in the rejected polarisation that couples
  back into the guided one interferes with it; for a polariser of amplitude rejection
  epsilon = 10^(ER/20) (ER the extinction ratio in dB, negative) and an intensity cross-coupling
  h = sin^2(xi) at the MIOC-pigtail axis misalignment xi, the amplitude-type phase error is bounded by
  dphi_p = epsilon h. The same misalignment costs the guided wave the splice loss 10 log10(cos^2 xi) dB.
* **1/f (flicker) noise of the electronics** (1/f 噪声). The preamplifier current noise is
  S_i(f) = i_n^2 (1 + f_c/f). Demodulation at the bias-modulation frequency f_m shifts the noise around
  f_m to the output, a white excess N_f = N_det sqrt(f_c/f_m) (why a high, proper modulation
  frequency helps); a fraction r of the baseband flicker leaking through the demodulator gives a
  rate PSD r^2 N_det^2 f_c / f = B^2/(2 pi f), i.e. a bias instability B = r N_det sqrt(2 pi f_c).

Environment (Book §1.1.3), as parameters the notebook varies: mean-wavelength drift of the
source with temperature (scale factor ~ 1/lambda, so dSF/SF = -dlambda/lambda), thermally
induced non-reciprocity (Shupe effect: a bias proportional to the rate of temperature
change), Faraday (magnetic) sensitivity (bias proportional to the axial field) and vibration
sensitivity (linear in acceleration and rectified, proportional to its mean square).

Closed loop (Book §1.1.2, "dynamic model")
------------------------------------------
Once per transit time tau = n_g L / c the demodulator produces an error sample proportional
to sin(dphi - phi_f); a digital integrator accumulates it into the rate word u, and the
phase-ramp (serrodyne) feedback, whose step height is u, returns phi_f = u one loop
period later (plus ``extra_delay`` = d pipeline periods). The square-wave bias modulation
and its synchronous demodulation are folded into the error sample (their net effect is the
sign-corrected slope G); for small errors this is the linear discrete loop

    u_k = u_{k-1} + G_L (phi_s,k - u_{k-1-d})      =>   H(z) = G_L z^(d+1) / (z^(d+1) - z^d + G_L)

from Sagnac phase to feedback phase, i.e. from input rate to output rate (divide by K_s),
with DC gain H(1) = 1 exactly: the digital integrator leaves no steady-state error. The
output word's least significant bit sets the output angle quantum.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..units import ARCSEC, DEG, DEG_PER_H, DEG_PER_SQRT_H, MINUTE, PPM
from ..validate import as_array, check_in_range, check_int, check_nonnegative, check_positive
from .errors import FogSpec

__all__ = ["FogDesign", "ClosedLoopFog", "OpticalErrors", "C_LIGHT", "Q_ELECTRON", "N2_SILICA",
           "kerr_moment_ratio_square_wave", "cross_coupling_db", "splice_loss_db"]

C_LIGHT = 299_792_458.0  #: speed of light in vacuum, m/s
Q_ELECTRON = 1.602176634e-19  #: elementary charge, C
N2_SILICA = 2.6e-20  #: nonlinear (Kerr) refractive index of fused silica, m^2/W
_DB_PER_NEPER = 10.0 / math.log(10.0)  # dB per neper of power: 10 log10(e)


def kerr_moment_ratio_square_wave(duty: float) -> float:
    """<I^2>/<I>^2 of a constant-intensity source switched on for a fraction ``duty`` of the time.

    On at I_0/duty, off otherwise: <I> = I_0, <I^2> = I_0^2/duty, so the ratio is 1/duty; the Kerr
    factor (ratio - 2) vanishes at duty = 0.5 (Book §1.1.1 item 3).

    Parameters
    ----------
    duty : float
        Fraction of the time the source is on, in (0, 1] (1 = a constant-intensity source).

    Returns
    -------
    float
        The intensity moment ratio <I^2>/<I>^2 = 1/duty (dimensionless, >= 1).

    Raises
    ------
    ValueError
        If ``duty`` is not a finite number > 0, or is > 1.
    TypeError
        If ``duty`` is not a real number.
    """
    duty = check_positive(duty, "duty")
    if duty > 1.0:
        raise ValueError(f"duty must be a fraction in (0, 1], got {duty}")
    return 1.0 / duty


def cross_coupling_db(misalignment_rad) -> np.ndarray:
    """Intensity cross-coupling 10 log10(sin^2 xi) (dB) of two polarisation axes misaligned by xi (rad).

    Parameters
    ----------
    misalignment_rad : array_like
        Axis misalignment xi (rad), any shape; every value non-zero and within ±pi/2.

    Returns
    -------
    numpy.ndarray
        The cross-coupling in dB (negative), same shape as ``misalignment_rad``.

    Raises
    ------
    ValueError
        If a value lies outside ±pi/2 rad (e.g. degrees were passed), is zero (-inf dB) or is not finite.
    TypeError
        If ``misalignment_rad`` is not real numeric array-like.
    """
    xi = as_array(misalignment_rad, "misalignment_rad")
    if np.any(np.abs(xi) > math.pi / 2):
        raise ValueError("misalignment_rad must be within ±pi/2 rad (was a value in degrees passed?)")
    if np.any(xi == 0):
        raise ValueError("misalignment_rad must be non-zero (zero misalignment gives -inf dB)")
    return 10.0 * np.log10(np.sin(xi) ** 2)


def splice_loss_db(misalignment_rad) -> np.ndarray:
    """Loss of the guided polarisation at a splice misaligned by xi (rad): 10 log10(cos^2 xi) dB (Book §1.1.1).

    Parameters
    ----------
    misalignment_rad : array_like
        Splice misalignment xi (rad), any shape; every value strictly within ±pi/2.

    Returns
    -------
    numpy.ndarray
        The loss in dB (<= 0, 0 at xi = 0), same shape as ``misalignment_rad``.

    Raises
    ------
    ValueError
        If a value has |xi| >= pi/2 rad (e.g. degrees were passed) or is not finite.
    TypeError
        If ``misalignment_rad`` is not real numeric array-like.
    """
    xi = as_array(misalignment_rad, "misalignment_rad")
    if np.any(np.abs(xi) >= math.pi / 2):
        raise ValueError("misalignment_rad must be within ±pi/2 rad (was a value in degrees passed?)")
    return 10.0 * np.log10(np.cos(xi) ** 2)


@dataclass(frozen=True)
class OpticalErrors:
    """The optical non-reciprocities and electronics 1/f noise of a :class:`FogDesign` (SI).

    Attributes
    ----------
    rayleigh_phase_rad : rms coherent-backscatter phase error phi_R (rad).
    rayleigh_arw : its white-noise equivalent N_R (rad/sqrt(s)).
    coherence_length_m : the coherent fibre section min(L_c, L) (m).
    kerr_phase_rad, kerr_bias : Kerr non-reciprocal phase (rad) and the rate bias it reads as (rad/s).
    polarization_phase_rad, polarization_bias : amplitude-type polarisation error bound (rad, rad/s).
    flicker_arw : white excess of the up-converted preamplifier 1/f noise (rad/sqrt(s)).
    flicker_bias_instability : bias instability B of the leaked baseband 1/f noise (rad/s).
    """

    rayleigh_phase_rad: float
    rayleigh_arw: float
    coherence_length_m: float
    kerr_phase_rad: float
    kerr_bias: float
    polarization_phase_rad: float
    polarization_bias: float
    flicker_arw: float
    flicker_bias_instability: float

    def summary(self) -> str:
        """A few lines in datasheet units.

        Returns
        -------
        str
            Four lines (Rayleigh, Kerr, polarisation, electronics 1/f) with phases in rad, ARW in
            deg/sqrt(h) and biases in deg/h.
        """
        return "\n".join([
            f"Rayleigh backscatter : phase {self.rayleigh_phase_rad:.3g} rad rms over {self.coherence_length_m:.3g} m "
            f"-> ARW {self.rayleigh_arw / DEG_PER_SQRT_H:.3g} deg/sqrt(h)",
            f"Kerr effect          : phase {self.kerr_phase_rad:.3g} rad -> bias "
            f"{self.kerr_bias / DEG_PER_H:.3g} deg/h",
            f"polarisation         : phase {self.polarization_phase_rad:.3g} rad -> bias "
            f"{self.polarization_bias / DEG_PER_H:.3g} deg/h",
            f"electronics 1/f      : ARW {self.flicker_arw / DEG_PER_SQRT_H:.3g} deg/sqrt(h), "
            f"B {self.flicker_bias_instability / DEG_PER_H:.3g} deg/h",
        ])


@dataclass(frozen=True)
class FogDesign:
    """Optical and environmental design of an interferometric FOG (Book §1.1).

    Attributes
    ----------
    fiber_length_m, coil_diameter_m : coil geometry L, D (m).
    wavelength_m : mean source wavelength (m).
    spectral_width_m : source FWHM spectral width (m), sets RIN ~ 1/delta_nu unless rin_per_hz > 0.
    source_power_w : source power coupled into the fibre path (W).
    loss_db : total loss from source to detector (couplers, Y-waveguide, splices, coil), dB.
    responsivity_a_w : detector responsivity R (A/W).
    detector_noise_a_sqrt_hz : preamplifier-referred current noise density i_n (A/sqrt(Hz)).
    modulation_rad : bias modulation depth phi_b (rad), 0 < phi_b < pi.
    rin_per_hz : relative intensity noise (1/Hz, one-sided); 0 means 1/delta_nu.
    group_index : fibre group index n_g (transit time tau = n_g L / c).
    wavelength_tc_ppm_per_degC : source mean-wavelength temperature coefficient (ppm/degC).
    shupe_deg_h_per_degC_per_min : thermal non-reciprocity bias per unit temperature rate.
    magnetic_deg_h_per_mT : Faraday-effect bias per mT of axial field.
    vib_deg_h_per_g : linear acceleration sensitivity (deg/h per g).
    vib_deg_h_per_g2 : vibration rectification (deg/h per g^2 of mean-square acceleration).
    rayleigh_loss_db_per_km : Rayleigh scattering loss of the fibre alpha_R (dB/km).
    backscatter_capture : fraction S of the scattered light the fibre guides backwards.
    coherence_length_m : source coherence length in the fibre; 0 means lambda^2/(n_g delta_lambda).
    backscatter_bandwidth_hz : bandwidth f_bs of the backscatter phase wander (Hz).
    coil_input_loss_db : loss from the source to the coil input (couplers, Y-junction), dB.
    split_ratio : fraction kappa of the coil power sent clockwise (0.5 = balanced).
    intensity_moment_ratio : <I^2>/<I>^2 of the source (2 thermal/broadband, 1 a constant laser).
    n2_m2_w, mode_area_m2 : Kerr index n_2 (m^2/W) and effective mode area A_eff (m^2).
    polarizer_extinction_db : Y-waveguide polarisation extinction ratio (dB, negative; the book: -60 dB).
    pigtail_misalignment_deg : MIOC-to-fibre polarisation-axis misalignment xi (deg).
    flicker_corner_hz : 1/f corner frequency f_c of the preamplifier current noise (Hz).
    flicker_leak : amplitude fraction r of baseband 1/f noise that reaches the output.
    modulation_freq_hz : bias-modulation frequency f_m (Hz); 0 means the proper frequency 1/(2 tau).

    Raises
    ------
    ValueError
        If a length, wavelength, width, power, responsivity, group index, backscatter bandwidth, n_2 or mode
        area is not > 0; a loss, noise, RIN, capture, coherence length, corner frequency, leak or modulation
        frequency is negative; ``modulation_rad`` is not in (0, pi); ``split_ratio`` or
        ``backscatter_capture`` is outside [0, 1]; ``intensity_moment_ratio`` < 1;
        ``polarizer_extinction_db`` is not negative; ``pigtail_misalignment_deg`` is outside [-45, 45]; or an
        environmental coefficient is not a finite real number.
    TypeError
        If a checked field is not a real number.
    """

    fiber_length_m: float = 1000.0
    coil_diameter_m: float = 0.1
    wavelength_m: float = 1550e-9
    spectral_width_m: float = 30e-9
    source_power_w: float = 2e-3
    loss_db: float = 15.0
    responsivity_a_w: float = 0.9
    detector_noise_a_sqrt_hz: float = 2e-12
    modulation_rad: float = math.pi / 2
    rin_per_hz: float = 0.0
    group_index: float = 1.468
    wavelength_tc_ppm_per_degC: float = 5.0
    shupe_deg_h_per_degC_per_min: float = 0.05
    magnetic_deg_h_per_mT: float = 0.5
    vib_deg_h_per_g: float = 0.01
    vib_deg_h_per_g2: float = 0.005
    rayleigh_loss_db_per_km: float = 0.15
    backscatter_capture: float = 1.5e-3
    coherence_length_m: float = 0.0
    backscatter_bandwidth_hz: float = 300.0
    coil_input_loss_db: float = 7.0
    split_ratio: float = 0.49
    intensity_moment_ratio: float = 2.0
    n2_m2_w: float = N2_SILICA
    mode_area_m2: float = 50e-12
    polarizer_extinction_db: float = -60.0
    pigtail_misalignment_deg: float = 1.0
    flicker_corner_hz: float = 10e3
    flicker_leak: float = 1e-3
    modulation_freq_hz: float = 0.0

    def __post_init__(self):
        for name in ("fiber_length_m", "coil_diameter_m", "wavelength_m", "spectral_width_m", "source_power_w",
                     "responsivity_a_w", "group_index", "backscatter_bandwidth_hz", "n2_m2_w", "mode_area_m2"):
            check_positive(getattr(self, name), name)
        for name in ("loss_db", "detector_noise_a_sqrt_hz", "rin_per_hz", "rayleigh_loss_db_per_km",
                     "backscatter_capture", "coherence_length_m", "coil_input_loss_db", "flicker_corner_hz",
                     "flicker_leak", "modulation_freq_hz"):
            check_nonnegative(getattr(self, name), name)
        check_in_range(self.modulation_rad, "modulation_rad", 0.0, math.pi, inclusive=False)
        check_in_range(self.split_ratio, "split_ratio", 0.0, 1.0)
        check_in_range(self.backscatter_capture, "backscatter_capture", 0.0, 1.0)
        check_in_range(self.intensity_moment_ratio, "intensity_moment_ratio", 1.0, math.inf)
        if not self.polarizer_extinction_db < 0:
            raise ValueError(f"polarizer_extinction_db must be negative (e.g. -60 dB), "
                             f"got {self.polarizer_extinction_db}")
        check_in_range(self.pigtail_misalignment_deg, "pigtail_misalignment_deg", -45.0, 45.0)
        for name in ("wavelength_tc_ppm_per_degC", "shupe_deg_h_per_degC_per_min", "magnetic_deg_h_per_mT",
                     "vib_deg_h_per_g", "vib_deg_h_per_g2"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"{name} must be a finite real number, got {v!r}")

    # ---------------------------------------------------------------- optics
    @property
    def scale_factor(self) -> float:
        """Sagnac scale factor K_s = 2 pi L D / (lambda c), rad of phase per rad/s (= s)."""
        return 2.0 * math.pi * self.fiber_length_m * self.coil_diameter_m / (self.wavelength_m * C_LIGHT)

    @property
    def transit_time(self) -> float:
        """Coil transit time tau = n_g L / c (s); the proper (eigen) modulation frequency is 1/(2 tau)."""
        return self.group_index * self.fiber_length_m / C_LIGHT

    @property
    def detector_power(self) -> float:
        """Peak power returned to the detector, P_d = P_source 10^(-loss/10) (W)."""
        return self.source_power_w * 10.0 ** (-self.loss_db / 10.0)

    @property
    def mean_current(self) -> float:
        """Mean photocurrent at the bias point, R P_d (1 + cos phi_b)/2 (A)."""
        return self.responsivity_a_w * self.detector_power * (1.0 + math.cos(self.modulation_rad)) / 2.0

    @property
    def phase_slope(self) -> float:
        """Demodulated current per rad of Sagnac phase, R P_d sin(phi_b)/2 (A/rad)."""
        return self.responsivity_a_w * self.detector_power * math.sin(self.modulation_rad) / 2.0

    @property
    def rin(self) -> float:
        """RIN (1/Hz): the given value, or 1/delta_nu with delta_nu = c delta_lambda / lambda^2."""
        if self.rin_per_hz > 0:
            return self.rin_per_hz
        return self.wavelength_m**2 / (C_LIGHT * self.spectral_width_m)

    def _arw_from_current_psd(self, s_i: float) -> float:
        return math.sqrt(s_i / 2.0) / (self.phase_slope * self.scale_factor)

    @property
    def arw_shot(self) -> float:
        """Shot-noise-limited ARW (rad/sqrt(s)): sqrt(q I) / (G K_s)."""
        return self._arw_from_current_psd(2.0 * Q_ELECTRON * self.mean_current)

    @property
    def arw_rin(self) -> float:
        """Relative-intensity-noise ARW (rad/sqrt(s)): I sqrt(RIN/2) / (G K_s)."""
        return self._arw_from_current_psd(self.mean_current**2 * self.rin)

    @property
    def arw_detector(self) -> float:
        """Detector/preamplifier-noise ARW (rad/sqrt(s)): i_n / sqrt(2) / (G K_s)."""
        return self._arw_from_current_psd(self.detector_noise_a_sqrt_hz**2)

    # ---------------------------------------------------------------- optical non-reciprocities
    @property
    def modulation_frequency(self) -> float:
        """Bias-modulation frequency f_m (Hz): the given one, or the proper frequency 1/(2 tau)."""
        return self.modulation_freq_hz if self.modulation_freq_hz > 0 else 0.5 / self.transit_time

    @property
    def coil_power(self) -> float:
        """Optical power entering the coil, both directions together (W)."""
        return self.source_power_w * 10.0 ** (-self.coil_input_loss_db / 10.0)

    def optical_errors(self) -> OpticalErrors:
        """Rayleigh, Kerr, polarisation and 1/f terms of this design (module docstring for the physics).

        Returns
        -------
        OpticalErrors
            Phases (rad), the rate biases they read as (rad/s), ARWs (rad/sqrt(s)) and the 1/f bias
            instability (rad/s) of this design.
        """
        k_s = self.scale_factor
        # Rayleigh: b = alpha_R S per metre, coherent over min(L_c, L)
        alpha_r = self.rayleigh_loss_db_per_km / _DB_PER_NEPER / 1000.0
        l_c = self.coherence_length_m or self.wavelength_m**2 / (self.group_index * self.spectral_width_m)
        l_coh = min(l_c, self.fiber_length_m)
        phi_r = math.sqrt(alpha_r * self.backscatter_capture * l_coh)
        t_bs = 1.0 / (2.0 * math.pi * self.backscatter_bandwidth_hz)
        # Kerr: (2 pi / lambda) (n2 / A_eff) L (P_cw - P_ccw) (<I^2>/<I>^2 - 2)
        dp = (2.0 * self.split_ratio - 1.0) * self.coil_power
        phi_k = (2.0 * math.pi / self.wavelength_m) * (self.n2_m2_w / self.mode_area_m2) * self.fiber_length_m \
            * dp * (self.intensity_moment_ratio - 2.0) + 0.0  # + 0.0: no negative zero
        # polarisation: epsilon h, epsilon = 10^(ER/20), h = sin^2 xi
        eps = 10.0 ** (self.polarizer_extinction_db / 20.0)
        phi_p = eps * math.sin(self.pigtail_misalignment_deg * DEG) ** 2
        # electronics 1/f: up-converted white excess and leaked baseband flicker
        return OpticalErrors(
            rayleigh_phase_rad=phi_r, rayleigh_arw=phi_r / k_s * math.sqrt(2.0 * t_bs), coherence_length_m=l_coh,
            kerr_phase_rad=phi_k, kerr_bias=phi_k / k_s, polarization_phase_rad=phi_p, polarization_bias=phi_p / k_s,
            flicker_arw=self.arw_detector * math.sqrt(self.flicker_corner_hz / self.modulation_frequency),
            flicker_bias_instability=self.flicker_leak * self.arw_detector * math.sqrt(2.0 * math.pi
                                                                                        * self.flicker_corner_hz),
        )

    @property
    def arw(self) -> float:
        """Total ARW (rad/sqrt(s)): root-sum-square of shot, RIN, detector, 1/f excess and Rayleigh terms."""
        opt = self.optical_errors()
        return math.sqrt(self.arw_shot**2 + self.arw_rin**2 + self.arw_detector**2 + opt.flicker_arw**2
                         + opt.rayleigh_arw**2)

    def arw_budget_deg_sqrt_h(self) -> dict[str, float]:
        """ARW contributions in deg/sqrt(h): "shot", "rin", "detector", "flicker", "rayleigh", "total".

        Returns
        -------
        dict of str to float
            Each term's ARW (deg/sqrt(h)) under the keys above; "total" is their root-sum-square (:attr:`arw`).
        """
        opt = self.optical_errors()
        return {"shot": self.arw_shot / DEG_PER_SQRT_H, "rin": self.arw_rin / DEG_PER_SQRT_H,
                "detector": self.arw_detector / DEG_PER_SQRT_H, "flicker": opt.flicker_arw / DEG_PER_SQRT_H,
                "rayleigh": opt.rayleigh_arw / DEG_PER_SQRT_H, "total": self.arw / DEG_PER_SQRT_H}

    # ---------------------------------------------------------------- environment
    def scale_factor_error(self, delta_temperature) -> np.ndarray:
        """Relative scale-factor error from source-wavelength drift: -k_lambda dT (dimensionless).

        Parameters
        ----------
        delta_temperature : array_like
            Temperature change dT from the reference (degC), any shape.

        Returns
        -------
        numpy.ndarray
            dSF/SF = -wavelength_tc_ppm_per_degC * 1e-6 * dT (dimensionless), same shape as ``delta_temperature``.
        """
        dT = as_array(delta_temperature, "delta_temperature")
        return -self.wavelength_tc_ppm_per_degC * PPM * dT

    def environment_bias(self, temperature_rate=0.0, magnetic_field_mt=0.0, accel_g=0.0) -> np.ndarray:
        """Environmental bias (rad/s): Shupe + Faraday + vibration terms (Book §1.1.3).

        bias = S dT/dt [degC/min] + k_B B [mT] + k_g a [g] + k_gg a^2 [g^2], each in deg/h, to rad/s.

        Parameters
        ----------
        temperature_rate : array_like, optional
            Rate of temperature change dT/dt (degC/s); default 0.
        magnetic_field_mt : array_like, optional
            Axial magnetic field B (mT); default 0.
        accel_g : array_like, optional
            Acceleration along the sensitive direction, or vibration amplitude (g); default 0.

        Returns
        -------
        numpy.ndarray
            The bias (rad/s), broadcast over the shapes of the three inputs.
        """
        tr = as_array(temperature_rate, "temperature_rate") * MINUTE  # degC/s -> degC/min
        b = as_array(magnetic_field_mt, "magnetic_field_mt")
        a = as_array(accel_g, "accel_g")
        deg_h = (self.shupe_deg_h_per_degC_per_min * tr + self.magnetic_deg_h_per_mT * b
                 + self.vib_deg_h_per_g * a + self.vib_deg_h_per_g2 * a * a)
        return deg_h * DEG_PER_H

    def fog_spec(self, **errors) -> FogSpec:
        """A :class:`FogSpec` carrying this design's optical errors; other terms given as keywords.

        ARW: the total of :meth:`arw_budget_deg_sqrt_h`; bias: Kerr + polarisation bias (deg/h);
        bias instability: the leaked 1/f noise. A keyword overrides the design's value, except that a
        given ``bias_deg_h`` or ``bias_instability_deg_h`` adds to (root-sum-squares with) it.

        Parameters
        ----------
        **errors : float
            Further :class:`FogSpec` fields in its datasheet units (``rrw_deg_h_sqrt_h=...``,
            ``scale_factor_ppm=...``); an unknown name makes :class:`FogSpec` raise ``TypeError``.

        Returns
        -------
        FogSpec
            The gyro error spec with this design's ARW, bias and bias instability and the given terms.
        """
        opt = self.optical_errors()
        values = {"arw_deg_sqrt_h": self.arw / DEG_PER_SQRT_H}
        values["bias_deg_h"] = (opt.kerr_bias + opt.polarization_bias) / DEG_PER_H + errors.pop("bias_deg_h", 0.0)
        values["bias_instability_deg_h"] = math.hypot(opt.flicker_bias_instability / DEG_PER_H,
                                                      errors.pop("bias_instability_deg_h", 0.0))
        values.update(errors)
        return FogSpec(**values)


@dataclass(frozen=True)
class ClosedLoopFog:
    """Digital closed-loop FOG as a discrete system (Book §1.1.2).

    Attributes
    ----------
    design : FogDesign (sets the Sagnac scale factor and the loop period tau).
    loop_gain : G_L = demodulator gain x integrator gain x feedback gain per loop period, 0 < G_L < 1.
    extra_delay : pipeline delay of ADC/FPGA/DAC in loop periods beyond the one inherent to the
        feedback (integer >= 0).
    word_bits : the feedback phase is 2 pi per 2^word_bits counts of the rate word (the digital
        ramp register); the output is the same word.

    Raises
    ------
    TypeError
        If ``design`` is not a :class:`FogDesign`, or ``extra_delay`` / ``word_bits`` is not an integer.
    ValueError
        If ``loop_gain`` is not in (0, 1), ``extra_delay`` < 0, ``word_bits`` < 4, or the loop with this gain
        and delay is unstable (a pole of z^(d+1) - z^d + G_L on or outside the unit circle).
    """

    design: FogDesign = FogDesign()
    loop_gain: float = 0.05
    extra_delay: int = 1
    word_bits: int = 20

    def __post_init__(self):
        if not isinstance(self.design, FogDesign):
            raise TypeError(f"design must be a FogDesign, got {type(self.design).__name__}")
        check_in_range(self.loop_gain, "loop_gain", 0.0, 1.0, inclusive=False)
        check_int(self.extra_delay, "extra_delay", minimum=0)
        check_int(self.word_bits, "word_bits", minimum=4)
        if not self._is_stable():
            raise ValueError(f"loop_gain {self.loop_gain} with extra_delay {self.extra_delay} gives an unstable loop")

    @property
    def loop_period(self) -> float:
        """Loop period = coil transit time tau (s): one demodulated error sample per tau."""
        return self.design.transit_time

    def _den(self) -> np.ndarray:
        # z^(d+1) - z^d + G  (d = extra_delay): characteristic polynomial
        d = self.extra_delay
        den = np.zeros(d + 2)
        den[0], den[1] = 1.0, -1.0
        den[-1] += self.loop_gain
        return den

    def _is_stable(self) -> bool:
        return bool(np.all(np.abs(np.roots(self._den())) < 1.0))

    def transfer_function(self):
        """python-control discrete TransferFunction from input rate to output rate (dt = tau).

        H(z) = G_L z^(d+1) / (z^(d+1) - z^d + G_L), d = extra_delay; H(1) = 1. The output word
        is updated in the period whose error it integrates (see :meth:`simulate`).

        Returns
        -------
        control.TransferFunction
            The discrete closed-loop transfer function with sample time ``dt`` = :attr:`loop_period` (s).
        """
        import control as ct  # lazy: python-control, about 0.5 s to import

        num = np.zeros(self.extra_delay + 2)
        num[0] = self.loop_gain
        return ct.tf(num, self._den(), dt=self.loop_period, name="fog_closed_loop")

    def dc_gain(self) -> float:
        """Static gain of the loop from input rate to output rate (exactly 1).

        Returns
        -------
        float
            H(1), the real part of python-control's DC gain of :meth:`transfer_function`.
        """
        import control as ct  # lazy: python-control, about 0.5 s to import

        return float(np.real(ct.dcgain(self.transfer_function())))

    def bandwidth(self) -> float:
        """-3 dB bandwidth (Hz) of the closed loop, by bisection on |H(e^{j w tau})|.

        Returns
        -------
        float
            The frequency (Hz) where |H| falls to 1/sqrt(2); the Nyquist frequency 1/(2 tau) if |H| stays
            above it up to there.
        """
        tf = self.transfer_function()
        nyq = 0.5 / self.loop_period
        lo, hi = 0.0, nyq

        def mag(f):
            return float(np.abs(tf(np.exp(2j * math.pi * f * self.loop_period))))

        if mag(hi) >= 1 / math.sqrt(2):
            return nyq
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            if mag(mid) >= 1 / math.sqrt(2):
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    def step_response(self, n: int = 200):
        """Unit step response (t (s), y) of the linear loop over ``n`` loop periods.

        Parameters
        ----------
        n : int, optional
            Number of loop periods (samples) to simulate, >= 2; default 200.

        Returns
        -------
        t : numpy.ndarray
            Sample times k tau (s), shape (n,).
        y : numpy.ndarray
            Output rate per unit input rate step (dimensionless), shape (n,).

        Raises
        ------
        TypeError
            If ``n`` is not an integer.
        ValueError
            If ``n`` < 2.
        """
        import control as ct  # lazy: python-control, about 0.5 s to import

        n = check_int(n, "n", minimum=2)
        t = np.arange(n) * self.loop_period
        resp = ct.step_response(self.transfer_function(), T=t)
        return resp.time, np.squeeze(resp.outputs)

    @property
    def phase_lsb(self) -> float:
        """Feedback phase per count of the rate word, 2 pi / 2^word_bits (rad)."""
        return 2.0 * math.pi / 2**self.word_bits

    @property
    def rate_lsb(self) -> float:
        """Rate per count of the word held for one loop period: phase_lsb / K_s (rad/s)."""
        return self.phase_lsb / self.design.scale_factor

    @property
    def angle_quantum(self) -> float:
        """Angle per output count accumulated over one loop period: rate_lsb * tau (rad)."""
        return self.rate_lsb * self.loop_period

    @property
    def quant_arcsec(self) -> float:
        """IEEE quantisation coefficient Q = angle_quantum / sqrt(12), arcsec (Book eq. 1-12)."""
        return self.angle_quantum / math.sqrt(12.0) / ARCSEC

    def simulate(self, rate) -> np.ndarray:
        """Run the nonlinear digital loop on a rate input sampled once per loop period.

        Error = sin(phi_s - phi_f) (the demodulated interferometer response, normalised so its
        slope at zero is 1), integrator with gain ``loop_gain`` rounded to integer counts of the
        rate word, feedback phi_f = counts * phase_lsb after 1 + extra_delay periods.
        Returns the output rate (rad/s) per loop period: counts * rate_lsb. Python loop:
        meant for step responses of a few thousand periods.

        Parameters
        ----------
        rate : array_like
            Input rotation rate (rad/s), shape (n,), one sample per loop period, n >= 1.

        Returns
        -------
        numpy.ndarray
            Output rate (rad/s), shape (n,): the rate word's counts times :attr:`rate_lsb`.

        Raises
        ------
        ValueError
            If ``rate`` is not one-dimensional, is empty or holds NaN/inf.
        TypeError
            If ``rate`` is not real numeric array-like.
        """
        w = as_array(rate, "rate", ndim=1, min_len=1)
        phi_s = self.design.scale_factor * w
        d = self.extra_delay
        lsb = self.phase_lsb
        g = self.loop_gain / lsb
        counts = np.zeros(w.size, dtype=np.int64)
        acc = 0.0
        for k in range(w.size):
            fb = counts[k - 1 - d] * lsb if k - 1 - d >= 0 else 0.0
            acc += g * math.sin(phi_s[k] - fb)
            counts[k] = int(round(acc))
        return counts * self.rate_lsb
