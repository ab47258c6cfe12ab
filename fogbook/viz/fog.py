"""Figures for notebook 01 (Book §1.1, §1.2.2): design trade-offs, optical non-reciprocities, the closed
loop, error terms, a static IMU.

Every function returns a matplotlib Figure and never calls ``plt.show()``.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from .._random import rng as as_rng
from ..allan import allan_deviation
from ..sim.errors import FogSpec, allan_closed_form, apply_gyro_errors, simulate_gyro_error
from ..sim.fog import ClosedLoopFog, FogDesign, kerr_moment_ratio_square_wave
from ..units import DEG_PER_H, DEG_PER_SQRT_H, G0
from ..validate import as_array, check_int, check_positive
from .style import loglog_grid, new_figure

__all__ = ["plot_design_tradeoff", "plot_optical_errors", "plot_closed_loop", "plot_error_terms",
           "plot_static_imu", "BOOK_RAYLEIGH_ORDER_RAD_S"]

#: Book §1.1.1 item 3: coherent Rayleigh backscatter can cause phase errors equivalent to a rate of
#: the order of 1e-4 rad/s
BOOK_RAYLEIGH_ORDER_RAD_S = 1e-4
_RUNNING_MEAN_POINTS = 400


def plot_design_tradeoff(design: FogDesign = FogDesign(), lengths_m=None, diameters_m=(0.05, 0.1, 0.2)):
    """Scale factor and ARW limits against fibre length for a few coil diameters (Book §1.1.1).

    Parameters
    ----------
    design : fogbook.sim.fog.FogDesign
        The optical design; its fibre length and coil diameter are varied.
    lengths_m : array_like, optional
        Fibre lengths (m) on the x axis; default 40 from 100 m to 5 km.
    diameters_m : sequence of float
        Coil diameters (m), one curve each.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    lengths = as_array(lengths_m if lengths_m is not None else np.geomspace(100, 5000, 40), "lengths_m", ndim=1)
    diameters = as_array(diameters_m, "diameters_m", ndim=1)
    fig, (a1, a2) = new_figure(1, 2, figsize=(11, 4))
    for d in diameters:
        ds = [replace(design, fiber_length_m=float(L), coil_diameter_m=float(d)) for L in lengths]
        a1.plot(lengths, [x.scale_factor for x in ds], label=f"D = {d * 100:.0f} cm")
        (line,) = a2.plot(lengths, [x.arw / DEG_PER_SQRT_H for x in ds], label=f"total, D = {d * 100:.0f} cm")
        a2.plot(lengths, [x.arw_shot / DEG_PER_SQRT_H for x in ds], ":", color=line.get_color(),
                label=f"shot only, D = {d * 100:.0f} cm")
    for ax in (a1, a2):
        loglog_grid(ax)
        ax.set_xlabel("fibre length L (m)")
        ax.legend(fontsize=8)
    a1.set_ylabel("Sagnac scale factor K_s (rad per rad/s)")
    a1.set_title("K_s = 2πLD/(λc)")
    a2.set_ylabel("angle random walk (deg/√h)")
    a2.set_title(f"noise limits, P = {design.source_power_w * 1e3:.1f} mW, loss {design.loss_db:.0f} dB")
    return fig


def plot_optical_errors(design: FogDesign = FogDesign()):
    """The four §1.1 optical/electronic error sources of ``design`` against the design choice that tames each.

    (a) Rayleigh backscatter: rms rate error and its ARW against the source coherence length (a broadband
    source's tens of micrometres against a laser's metres), with the book's order of 1e-4 rad/s;
    (b) Kerr bias against the duty cycle of a square-wave-modulated constant-intensity source (zero at 50 %),
    with the thermal broadband source (also zero); (c) polarisation bias bound against the MIOC pigtail
    misalignment for three extinction ratios, the book's 2 deg and 5 deg marked; (d) detector-noise ARW with
    the up-converted 1/f excess against the modulation frequency, the proper frequency marked.

    Parameters
    ----------
    design : fogbook.sim.fog.FogDesign
        The optical design whose error sources are drawn.

    Returns
    -------
    matplotlib.figure.Figure
        The four-panel figure.
    """
    fig, axes = new_figure(2, 2, figsize=(10.5, 7.0))
    (a1, a2), (a3, a4) = axes
    # (a) Rayleigh
    lengths = np.geomspace(1e-5, 1e4, 60)
    errs = [replace(design, coherence_length_m=float(lc)).optical_errors() for lc in lengths]
    k_s = design.scale_factor
    a1.plot(lengths, [e.rayleigh_phase_rad / k_s / DEG_PER_H for e in errs], label="rms rate error (°/h)")
    a1.plot(lengths, [e.rayleigh_arw / DEG_PER_SQRT_H for e in errs], "--", label="as ARW (°/√h)")
    a1.axhline(BOOK_RAYLEIGH_ORDER_RAD_S / DEG_PER_H, color="k", lw=0.8, ls=":",
               label="book: order of 1e-4 rad/s")
    own = design.optical_errors().coherence_length_m
    a1.axvline(own, color="tab:green", lw=0.8, label=f"this source, L_c = {own * 1e6:.0f} µm")
    loglog_grid(a1, minor=False)
    a1.set_xlabel("coherence length in the fibre (m)")
    a1.set_title("(a) Rayleigh backscatter")
    a1.legend(fontsize=7)
    # (b) Kerr
    duty = np.linspace(0.2, 1.0, 81)
    laser = replace(design, split_ratio=design.split_ratio if design.split_ratio != 0.5 else 0.49)
    kerr = [replace(laser, intensity_moment_ratio=kerr_moment_ratio_square_wave(float(d))).optical_errors()
            .kerr_bias / DEG_PER_H for d in duty]
    a2.plot(duty * 100, kerr, label=f"laser, square wave, split {laser.split_ratio:.2f}")
    a2.axhline(0.0, color="k", lw=0.7)
    a2.plot([50.0], [0.0], "o", color="tab:red", label="50 % duty: zero")
    a2.plot([100.0], [replace(laser, intensity_moment_ratio=2.0).optical_errors().kerr_bias / DEG_PER_H], "s",
            color="tab:green", label="broadband (thermal) source: zero")
    a2.set_xlabel("square-wave duty cycle (%)")
    a2.set_ylabel("Kerr bias (°/h)")
    a2.set_title("(b) Kerr effect")
    a2.legend(fontsize=7)
    # (c) polarisation
    xi = np.linspace(0.1, 6.0, 60)
    for er in (-40.0, -50.0, -60.0):
        a3.semilogy(xi, [replace(design, polarizer_extinction_db=er, pigtail_misalignment_deg=float(x))
                         .optical_errors().polarization_bias / DEG_PER_H for x in xi], label=f"extinction {er:.0f} dB")
    for x in (2.0, 5.0):
        a3.axvline(x, color="k", lw=0.7, ls=":")
    a3.set_xlabel("MIOC–pigtail axis misalignment ξ (deg); book: 2° and 5° dotted")
    a3.set_ylabel("polarisation bias bound (°/h)")
    a3.set_title("(c) polarisation cross-coupling")
    a3.grid(True, which="major", alpha=0.4)
    a3.legend(fontsize=7)
    # (d) 1/f noise
    f_m = np.geomspace(1e2, 1e6, 60)
    n_det = design.arw_detector / DEG_PER_SQRT_H
    a4.loglog(f_m, n_det * np.sqrt(1.0 + design.flicker_corner_hz / f_m), label="detector white + 1/f excess")
    a4.axhline(n_det, color="k", lw=0.7, ls=":", label="detector white floor")
    a4.axvline(0.5 / design.transit_time, color="tab:green", lw=0.8,
               label=f"proper frequency {0.5 / design.transit_time / 1e3:.0f} kHz")
    a4.set_xlabel("bias-modulation frequency f_m (Hz)")
    a4.set_ylabel("ARW (°/√h)")
    a4.set_title(f"(d) electronics 1/f noise, corner {design.flicker_corner_hz / 1e3:.0f} kHz")
    a4.grid(True, which="major", alpha=0.4)
    a4.legend(fontsize=7)
    return fig


def plot_closed_loop(loop: ClosedLoopFog = ClosedLoopFog(), n_step: int = 200):
    """Bode magnitude/phase and step response of the closed-loop FOG (python-control).

    Parameters
    ----------
    loop : fogbook.sim.fog.ClosedLoopFog
        The digital closed loop.
    n_step : int
        Samples of the step response.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import control as ct  # lazy: python-control, about 0.5 s to import

    tf = loop.transfer_function()
    nyq = 0.5 / loop.loop_period
    f = np.geomspace(nyq * 1e-4, nyq * 0.999, 400)
    resp = ct.frequency_response(tf, 2 * np.pi * f)
    mag = np.squeeze(resp.magnitude)
    phase = np.unwrap(np.squeeze(resp.phase))
    bw = loop.bandwidth()
    fig, (a1, a2, a3) = new_figure(1, 3, figsize=(13, 3.8))
    a1.semilogx(f, 20 * np.log10(mag))
    a1.axhline(-3.0, color="k", lw=0.7, ls=":")
    a1.axvline(bw, color="k", lw=0.7, ls="--", label=f"-3 dB at {bw:.0f} Hz")
    a1.set_xlabel("frequency (Hz)")
    a1.set_ylabel("|H| (dB)")
    a1.legend()
    a1.set_title("input rate → output rate")
    a2.semilogx(f, np.degrees(phase))
    a2.set_xlabel("frequency (Hz)")
    a2.set_ylabel("phase (deg)")
    t, y = loop.step_response(check_int(n_step, "n_step", minimum=2))
    a3.step(t * 1e3, y, where="post")
    a3.axhline(1.0, color="k", lw=0.7, ls=":")
    a3.set_xlabel("time (ms)")
    a3.set_ylabel("output / input")
    a3.set_title(f"step response, G = {loop.loop_gain:g}, delay {loop.extra_delay + 1}τ")
    for ax in (a1, a2, a3):
        ax.grid(True, alpha=0.4)
    return fig


def _error_output(name, item, n: int, fs: float, gen) -> tuple[FogSpec, np.ndarray]:
    """(spec, error-only output) of one row of :func:`plot_error_terms`."""
    if isinstance(item, FogSpec):
        return item, simulate_gyro_error(item, n, fs, gen)
    if isinstance(item, tuple) and len(item) == 2 and isinstance(item[0], FogSpec):
        spec, true_rate = item
        true_rate = as_array(true_rate, "true_rate", ndim=1, shape=(n,))
        return spec, apply_gyro_errors(true_rate, spec, fs, gen) - true_rate
    raise TypeError(f"terms[{name!r}] must be a FogSpec or (FogSpec, true_rate)")


def plot_error_terms(terms: dict, fs: float = 10.0, n: int = 200_000, rng=None, show_seconds: float = 600.0,
                     n_runs: int = 1):
    """One row per error term: its output in time (left) and its Allan deviation with the closed form (right).

    With ``n_runs = 1`` the simulated Allan points carry the book's relative error bars
    1/sqrt(2 (N/m - 1)) (§1.2.3). With ``n_runs > 1`` the right panel shows the ensemble: the range of the
    ``n_runs`` single-record curves (shaded), one of them (grey dots) and the ensemble Allan deviation
    sqrt(mean of the Allan variances) (dots), which follows the closed form at every tau — a single record's
    last octaves rest on two or three clusters and scatter widely around it.

    Parameters
    ----------
    terms : dict
        Row label → a FogSpec (error-only output at zero input) or a pair (FogSpec, true_rate (n,) rad/s):
        then the row shows output minus true rate for that input (quantisation needs a moving input to show
        its white angle error).
    fs : float
        Sampling rate (Hz).
    n : int
        Samples per record.
    rng : numpy.random.Generator or int, optional
        Source of the noise.
    show_seconds : float
        Length of the time panel (s).
    n_runs : int
        Records per term (see above).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    TypeError
        If ``terms`` is not a non-empty dict of name → FogSpec or (FogSpec, true_rate).
    """
    fs = check_positive(fs, "fs")
    n = check_int(n, "n", minimum=100)
    n_runs = check_int(n_runs, "n_runs", minimum=1)
    gen = as_rng(rng)
    if not terms:
        raise TypeError("terms must be a non-empty dict of name -> FogSpec or (FogSpec, true_rate)")
    fig, axes = new_figure(len(terms), 2, figsize=(11, 2.3 * len(terms)), squeeze=False)
    k = min(n, int(show_seconds * fs))
    t = np.arange(k) / fs
    for (name, item), (a1, a2) in zip(terms.items(), axes):
        spec, y = _error_output(name, item, n, fs, gen)
        a1.plot(t, y[:k] / DEG_PER_H, lw=0.6)
        a1.set_ylabel(f"{name}\n(deg/h)")
        res = allan_deviation(y, fs, taus="octave")
        scale = 1.0 / DEG_PER_H
        if n_runs == 1:
            # the book's relative error 1/sqrt(2 (N/m - 1)) (§1.2.3), a white-noise formula that is optimistic
            # for slowly correlated terms in the last octaves (two or three clusters)
            a2.errorbar(res.taus, res.adev * scale, yerr=res.book_delta * res.adev * scale, fmt="o", ms=3,
                        elinewidth=0.8, capsize=0, label="simulated ± book error")
        else:
            runs = np.vstack([res.adev] + [allan_deviation(_error_output(name, item, n, fs, gen)[1], fs,
                                                           taus=res.taus).adev for _ in range(n_runs - 1)])
            a2.fill_between(res.taus, runs.min(axis=0) * scale, runs.max(axis=0) * scale, color="0.85",
                            label=f"range of {n_runs} records")
            a2.plot(res.taus, res.adev * scale, ".", color="0.45", ms=4, label="one record")
            a2.plot(res.taus, np.sqrt(np.mean(runs**2, axis=0)) * scale, "o", ms=3.5, label="ensemble")
        a2.plot(res.taus, allan_closed_form(spec, res.taus) * scale, "-", label="closed form")
        loglog_grid(a2, minor=False)
        a2.set_ylabel("σ(τ) (deg/h)")
        a2.legend(fontsize=7)
    axes[-1, 0].set_xlabel("time (s)")
    axes[-1, 1].set_xlabel("τ (s)")
    return fig


def plot_static_imu(data, truth):
    """Running means of a static IMU's gyros and accelerometers against Earth rate and gravity in body axes.

    Parameters
    ----------
    data : fogbook.sim.imu.ImuData
        The simulated static record (:meth:`fogbook.sim.Imu.measure`).
    truth : fogbook.sim.MotionTruth
        Its exact motion (the body-axis Earth rate and gravity).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, (a1, a2) = new_figure(1, 2, figsize=(11, 3.8))
    t = data.t[1:]
    k = np.arange(1, t.size + 1)[:, None]
    # running means at ~400 log-spaced instants: the curves are smooth on the log axis, and drawing every
    # sample of a long record costs seconds
    keep = np.unique(np.geomspace(1, t.size, min(t.size, _RUNNING_MEAN_POINTS)).astype(int) - 1)
    gm = (np.cumsum(data.rates, axis=0) / k / DEG_PER_H)[keep]
    am = (np.cumsum(data.specific_force, axis=0) / k / G0 * 1e3)[keep]
    t = t[keep]
    w_ref = truth.rates.mean(0) / DEG_PER_H
    f_ref = truth.specific_force.mean(0) / G0 * 1e3
    for i, axis in enumerate("xyz"):
        (l1,) = a1.plot(t, gm[:, i] - w_ref[i], label=f"{axis}: ref {w_ref[i]:+.3f} deg/h")
        (l2,) = a2.plot(t, am[:, i] - f_ref[i], label=f"{axis}: ref {f_ref[i]:+.2f} mg")
    a1.set_ylabel("running mean − Earth rate in body (deg/h)")
    a2.set_ylabel("running mean − gravity reaction in body (mg)")
    for ax in (a1, a2):
        ax.set_xscale("log")
        ax.set_xlabel("averaging time (s)")
        ax.axhline(0.0, color="k", lw=0.7)
        ax.grid(True, alpha=0.4)
        ax.legend(fontsize=8)
    return fig
