"""A one-page noise report of one sensor axis, for a student to hand in (Book §1.2, §1.3; Appendix B).

:func:`report_page` lays out, on one A4 portrait page:

1. the Allan deviation of the axis with its chi-square band, every fitted noise term
   (sigma_k(tau): sigma_N^2 = N^2 / tau, eq. 1-4; the bias-instability curve of eq. 1-6;
   sigma_K^2 = K^2 tau / 3, eq. 1-8) and the total model over the tau range it was fitted on
   (:func:`fogbook.viz.allan.plot_allan`);
2. the fitted terms as text, in datasheet units with their intervals, and the GJB 2426A bias
   stabilities (10 s and 100 s smoothing);
3. the AR (or ARMA) model of the axis, x_t = sum phi_i x_{t-i} + e_t + sum theta_j e_{t-j}
   (Book §1.3.2), its residual variance, information criteria and the Ljung-Box whiteness test
   of its residuals (Book §1.3.3);
4. the record's metadata (file, sampling rate, length, unit, the checks made on it).

The function returns a :class:`matplotlib.figure.Figure` and never calls ``plt.show()``; save it
with ``fig.savefig("report.pdf")``.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from .. import __version__
from ..allan import ImuNoiseReport
from ..timeseries import ArmaModel, LjungBox
from .allan import plot_allan
from .style import new_figure

__all__ = ["report_page", "PANEL_TITLES"]

#: titles of the four panels, top to bottom then left to right (tests and students find panels by them)
PANEL_TITLES = ("Allan deviation and fitted noise terms", "Noise terms", "AR model", "Record")

#: A4 portrait (inches)
_A4 = (8.27, 11.69)
_MONO = {"family": "monospace", "size": 7.2}
#: characters of that font across the page and across half of it
_FULL_WIDTH, _HALF_WIDTH = 108, 54


def _text_panel(ax, title: str, text: str, width: int) -> None:
    """``text`` in monospace, every line wrapped at ``width`` characters (continuations indented)."""
    ax.set_axis_off()
    ax.set_title(title, loc="left", fontsize=10, fontweight="bold")
    lines = [_wrap(ln, width, indent=len(ln) - len(ln.lstrip()) + 4) for ln in text.splitlines()]
    ax.text(0.0, 1.0, "\n".join(lines), transform=ax.transAxes, va="top", ha="left", fontdict=_MONO)


def _terms_text(axis) -> str:
    f = axis.fit
    lines = [f"{axis.name} ({axis.quantity}); fit over tau {f.tau_range[0]:.3g}-{f.tau_range[1]:.3g} s, "
             f"reduced chi2 {f.chi2_reduced:.2f}, "
             f"{'describes the curve' if f.describes else 'does NOT describe the curve over all tau'}",
             f.table()]
    lines += [f"{k} left out: {why}" for k, why in (f.dropped or {}).items()]
    lines.append(f"bias stability (GJB 2426A, 1 sigma): 10 s {axis.bias_stability_10s:.4g}, "
                 f"100 s {axis.bias_stability_100s:.4g} {axis.stability_unit}")
    if f.message:
        lines.append("warning: " + f.message)
    if f.note:
        lines.append("note: " + f.note)
    lines += ["check: " + g.line() for g in axis.findings if g.severity != "note"]
    return "\n".join(lines)


def _wrap(line: str, width: int, indent: int = 4) -> str:
    """One line broken at spaces into pieces of at most ``width`` characters (a longer word stays whole)."""
    if len(line) <= width:
        return line
    cut = line.rfind(" ", indent + 1, width + 1)
    if cut <= indent:
        return line
    return line[:cut] + "\n" + _wrap(" " * indent + line[cut + 1:], width, indent)


def _coefficients(name: str, values: np.ndarray, errors: np.ndarray) -> list[str]:
    return [f"  {name}_{i + 1} = {v:+.4f}" + (f" +/- {e:.4f}" if np.isfinite(e) else "")
            for i, (v, e) in enumerate(zip(values, errors))]


def _ar_text(model: ArmaModel | None, ljung: LjungBox | None, unit: str, note: str) -> str:
    if model is None:
        return "no AR model given"
    p, q = model.order
    err = np.asarray(model.stderr, dtype=float)
    err = err if err.size == p + q else np.full(p + q, np.nan)
    lines = [f"ARMA({p}, {q}) by {model.method}, {model.n_obs} samples" + (f"; {note}" if note else "")]
    lines += _coefficients("phi", model.ar, err[:p]) + _coefficients("theta", model.ma, err[p:])
    lines.append(f"  residual variance sigma^2 = {model.sigma2:.4g} ({unit})^2")
    lines.append(f"  stationary: {'yes' if model.is_stationary else 'no'}; "
                 f"invertible: {'yes' if model.is_invertible else 'no'}")
    lines.append(f"  AIC {model.aic:.1f}, BIC {model.bic:.1f}")
    if ljung is not None:
        lines.append(f"Ljung-Box on the residuals, {ljung.lags} lags: Q = {ljung.statistic:.2f}, "
                     f"{ljung.dof} dof, p = {ljung.p_value:.3f}")
        lines.append(f"  residuals {'white' if ljung.white else 'NOT white'} at the test's level")
    return "\n".join(lines)


def _meta_text(report: ImuNoiseReport, axis_name: str, metadata: Mapping[str, object] | None) -> str:
    rows = {"file": report.source or "-", "axis": axis_name, "samples": f"{report.n_samples}",
            "sampling rate": f"{report.fs:g} Hz",
            "length": f"{report.n_samples / report.fs:.1f} s ({report.n_samples / report.fs / 3600:.2f} h)"}
    rows.update({str(k): str(v) for k, v in (metadata or {}).items()})
    rows["made with"] = f"fogbook {__version__}"
    width = max(len(k) for k in rows)
    return "\n".join(f"{k:<{width}s}  {v}" for k, v in rows.items())


def report_page(report: ImuNoiseReport, axis: str, *, ar_model: ArmaModel | None = None,
                ljung: LjungBox | None = None, ar_unit: str = "deg/h", ar_note: str = "",
                metadata: Mapping[str, object] | None = None, title: str = ""):
    """One A4 page: Allan curve with fitted terms, the terms table, the AR model, the metadata.

    Parameters
    ----------
    report : ImuNoiseReport
        From :func:`fogbook.allan.imu_noise_report` (or ``fogbook analyse``'s ``analyse_file``).
    axis : str
        Name of the axis to report (``report[axis]``), e.g. "gyro_x" or "gyro z".
    ar_model, ljung : optional
        The AR/ARMA model of the axis (:func:`fogbook.timeseries.fit_ar`, ``fit_arma`` or
        ``select_order(...).model``) and the Ljung-Box test of its residuals.
    ar_unit : str
        Unit of the series the AR model was fitted to (labels sigma^2).
    ar_note : str
        What the model was fitted to (e.g. "first 600 s, mean removed").
    metadata : mapping, optional
        Extra lines for the record panel (site, sensor, checks made, student's name ...).
    title : str
        Page title (default: "Noise report: <file> <axis>").

    Returns
    -------
    matplotlib.figure.Figure with four axes titled as :data:`PANEL_TITLES`.

    Raises
    ------
    TypeError
        If ``report`` is not an ``ImuNoiseReport``, ``ar_model`` not an ``ArmaModel`` or ``ljung`` not a
        ``LjungBox`` result.
    """
    if not isinstance(report, ImuNoiseReport):
        raise TypeError(f"report must be an ImuNoiseReport, got {type(report).__name__}")
    if ar_model is not None and not isinstance(ar_model, ArmaModel):
        raise TypeError(f"ar_model must be an ArmaModel, got {type(ar_model).__name__}")
    if ljung is not None and not isinstance(ljung, LjungBox):
        raise TypeError(f"ljung must be a LjungBox result, got {type(ljung).__name__}")
    a = report[axis]
    fig, axes = new_figure(3, 2, figsize=_A4, gridspec_kw={"height_ratios": [3.0, 1.9, 1.6]})
    gs = axes[0, 0].get_gridspec()
    for ax in (*axes[0], *axes[1]):
        ax.remove()
    ax_allan, ax_terms = fig.add_subplot(gs[0, :]), fig.add_subplot(gs[1, :])
    plot_allan(a.allan, a.fit, ax=ax_allan)
    ax_allan.set_title(PANEL_TITLES[0], loc="left", fontsize=10, fontweight="bold")
    _text_panel(ax_terms, PANEL_TITLES[1], _terms_text(a), _FULL_WIDTH)
    _text_panel(axes[2, 0], PANEL_TITLES[2], _ar_text(ar_model, ljung, ar_unit, ar_note), _HALF_WIDTH)
    _text_panel(axes[2, 1], PANEL_TITLES[3], _meta_text(report, axis, metadata), _HALF_WIDTH)
    fig.suptitle(title or f"Noise report: {report.source or 'record'}, {axis}", fontsize=12)
    return fig
