"""Figures and the sampling-time slider of notebook 12, the FOG north finder (Book §7.2-7.4).

* :func:`plot_budget` — the error budget of each scheme, term by term;
* :func:`plot_heading_dependence` — heading error against the heading itself (one gyro in two positions
  against the two-gyro schemes);
* :func:`plot_monte_carlo` — Monte Carlo error histograms with the budget's normal density;
* :class:`DwellExplorer` — dwell (sampling) time and ARW sliders (log scales) → north-finding error curves
  of each scheme against the dwell per position, the optimum of each marked (Book §7.3.3).

Figure functions return a Figure and never call ``plt.show()``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from matplotlib.ticker import LogLocator, NullLocator

from .. import northfinder as nf
from ..studies.northfinder import MonteCarloResult
from ..units import DEG, DEG_PER_H_PER_SQRT_H, DEG_PER_SQRT_H, from_si
from ..validate import check_in_range, check_int, check_positive
from .explorer import Explorer, SliderSpec
from .style import loglog_grid, new_figure

__all__ = ["plot_budget", "plot_heading_dependence", "plot_monte_carlo", "DwellExplorer", "DwellResult",
           "DEFAULT_SCHEMES"]

#: (label, positions, n_gyros) of the curves the explorer draws
DEFAULT_SCHEMES = (("two-position, 2 FOGs", nf.scheme_positions("two"), 2),
                   ("four-position, 2 FOGs", nf.scheme_positions("four"), 2),
                   ("8-position, 2 FOGs", nf.scheme_positions("multi", 8), 2))


def plot_budget(budgets: Mapping[str, nf.NorthFinderBudget]):
    """Horizontal bars of ``|term|`` (arcsec) per scheme (Book §7.2); random terms are 1 sigma.

    Parameters
    ----------
    budgets : mapping of str to fogbook.northfinder.NorthFinderBudget
        Scheme label → its budget.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        If ``budgets`` is empty.
    """
    if not budgets:
        raise ValueError("budgets must name at least one NorthFinderBudget")
    names = [t for t in nf.TERMS if any(abs(float(np.atleast_1d(b.terms[t])[0])) > 0 for b in budgets.values())]
    fig, ax = new_figure(figsize=(8, 0.45 * max(len(names), 3) + 1.5))
    height = 0.8 / len(budgets)
    y = np.arange(len(names))
    for i, (label, b) in enumerate(budgets.items()):
        vals = [abs(from_si(float(np.atleast_1d(b.terms[t])[0]), "arcsec")) for t in names]
        ax.barh(y + i * height, vals, height, label=f"{label}: total {from_si(float(np.atleast_1d(b.total)[0]), 'arcsec'):.3g}\"")
    ax.set_yticks(y + 0.4 - height / 2, [t.replace("_", " ") + (" (1σ)" if t in nf.RANDOM_TERMS else "")
                                         for t in names])
    ax.set_xscale("log")
    ax.set_xlabel("|heading error| (arcsec)")
    ax.invert_yaxis()
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("north-finding error budget by term")
    return fig


def plot_heading_dependence(latitude: float, dwell: float, errors: nf.NorthFinderErrors, *, gap: float = 0.0,
                            points: int = 181):
    """Total budgeted error (arcsec) against the heading for one gyro at 0/180 deg and the two-gyro schemes.

    Book §7.2.1.

    Parameters
    ----------
    latitude : float
        Latitude (rad).
    dwell : float
        Dwell per position (s).
    errors : fogbook.northfinder.NorthFinderErrors
        The error sources.
    gap : float
        Time between dwells (s).
    points : int
        Headings on the x axis.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    points = check_int(points, "points", minimum=8)
    heads = np.linspace(-math.pi, math.pi, points)
    fig, ax = new_figure(figsize=(8, 3.8))
    cases = (("two-position, 1 FOG", nf.scheme_positions("two"), 1),) + DEFAULT_SCHEMES[:2]
    for label, pos, k in cases:
        vals = []
        for h in heads:
            try:
                vals.append(from_si(nf.error_budget(pos, h, latitude, dwell, errors, gap=gap, n_gyros=k).total, "arcsec"))
            except ValueError:          # the single gyro along the meridian: infinite error
                vals.append(np.nan)
        ax.plot(heads / DEG, vals, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("heading ψ (deg, counter-clockwise from north)")
    ax.set_ylabel("heading error (arcsec, rms)")
    ax.set_xticks(np.arange(-180, 181, 45))
    ax.legend(fontsize=8)
    ax.set_title(f"dwell {dwell:.0f} s per position")
    return fig


def plot_monte_carlo(results: Mapping[str, MonteCarloResult], term: str = "total"):
    """Histograms of Monte Carlo heading errors (arcsec) with the budget's normal density N(0, budget ``term``).

    Parameters
    ----------
    results : mapping of str to fogbook.studies.northfinder.MonteCarloResult
        Scheme label → its Monte Carlo result.
    term : str
        The budget term whose sigma the density uses.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        If ``results`` is empty.
    """
    if not results:
        raise ValueError("results must name at least one MonteCarloResult")
    fig, axes = new_figure(1, len(results), figsize=(3.6 * len(results), 3.2), squeeze=False)
    for ax, (label, mc) in zip(axes[0], results.items()):
        e = from_si(mc.errors, "arcsec")
        sig = from_si(float(np.atleast_1d(getattr(mc.budget, term))[0]), "arcsec")
        ax.hist(e, bins=30, density=True, alpha=0.6, label=f"{mc.errors.size} runs, std {np.std(e, ddof=1):.3g}\"")
        x = np.linspace(-4 * sig, 4 * sig, 200)
        ax.plot(x, np.exp(-0.5 * (x / sig) ** 2) / (sig * math.sqrt(2 * math.pi)), label=f"budget σ {sig:.3g}\"")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("heading error (arcsec)")
        ax.legend(fontsize=7)
    return fig


@dataclass(frozen=True)
class DwellResult:
    """What the dwell explorer shows, per scheme label.

    Attributes
    ----------
    dwell : float
        The slider's dwell per position (s).
    arw_deg_sqrt_h : float
        The slider's ARW (deg/sqrt(h)).
    error_at_dwell : dict of str to float
        The error at that dwell (rad).
    optimum_dwell : dict of str to float
        The dwell of least error (s).
    optimum_error : dict of str to float
        Its error (rad).
    optimum_time : dict of str to float
        Its total time, dwells and gaps (s).
    """

    dwell: float
    arw_deg_sqrt_h: float
    error_at_dwell: dict
    optimum_dwell: dict
    optimum_error: dict
    optimum_time: dict

    def summary(self) -> str:
        """One line per scheme: the error at the dwell and the best dwell with its error and total time.

        Returns
        -------
        str
            The lines, headed by the dwell and N.
        """
        lines = [f"dwell {self.dwell:.3g} s, N = {self.arw_deg_sqrt_h:.3g} deg/√h"]
        for k in self.error_at_dwell:
            lines.append(f"{k:24s} {from_si(self.error_at_dwell[k], 'arcsec'):8.3g}\" at the dwell;"
                         f" best {self.optimum_dwell[k]:7.3g} s/position -> "
                         f"{from_si(self.optimum_error[k], 'arcsec'):7.3g}\" in {self.optimum_time[k]:7.4g} s")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()


class DwellExplorer(Explorer):
    """Sampling-time slider (Book §7.3.3): dwell per position and ARW (log sliders) → error curves per scheme.

    The bias instability (the simulator's model through ``adev``), the rate random walk and the gap between
    dwells are fixed; the ARW enters the budget as N^2 ``|w|^2`` / T, so the non-ARW part of every curve is
    computed once and an update only rescales.

    Parameters
    ----------
    latitude : float
        Latitude (rad).
    adev : callable, optional
        tau -> Allan deviation (rad/s) of the gyro's correlated noise, or None.
    rrw_deg_h_sqrt_h : float
        Rate random walk K (deg/h/sqrt(h)).
    gap : float
        Seconds between dwells (slew + settle).
    heading : float
        The heading the curves are computed for (rad).
    schemes : sequence of (str, int, int)
        (label, positions, n_gyros) per curve.
    points : int
        Dwell grid size of the curves.
    """

    figsize = (8.0, 3.8)
    dpi = 80

    def __init__(self, latitude: float = 34.246 * DEG, adev=None, rrw_deg_h_sqrt_h: float = 0.0, gap: float = 10.0,
                 heading: float = 0.5, schemes: Sequence = DEFAULT_SCHEMES, points: int = 60) -> None:
        self.latitude = nf.check_latitude(latitude)
        self.gap = check_in_range(gap, "gap", 0.0, 1e4)
        self.heading = float(heading)
        self.schemes = tuple(schemes)
        self.points = check_int(points, "points", minimum=10)
        self.dwells = np.geomspace(1.0, 1e4, self.points)
        base = nf.NorthFinderErrors(bias_instability_adev=adev, rrw=check_in_range(rrw_deg_h_sqrt_h, "rrw_deg_h_sqrt_h", 0.0, 1e3) * DEG_PER_H_PER_SQRT_H)
        unit = nf.NorthFinderErrors(arw=1.0)
        self._rest, self._arw_coeff = {}, {}
        for label, pos, k in self.schemes:
            self._rest[label] = nf.error_vs_dwell(pos, self.heading, self.latitude, self.dwells, base, gap=self.gap,
                                                  n_gyros=k).total ** 2
            self._arw_coeff[label] = nf.error_vs_dwell(pos, self.heading, self.latitude, self.dwells, unit,
                                                       gap=self.gap, n_gyros=k).arw ** 2
        self._n_pos = {label: np.asarray(pos).size for label, pos, _ in self.schemes}
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        return {"dwell_s": SliderSpec(100.0, 1.0, 1e4, log=True, step=0.02, label="dwell per position T (s)"),
                "arw_deg_sqrt_h": SliderSpec(0.005, 1e-4, 0.1, log=True, step=0.02, label="ARW N (°/√h)")}

    def build(self, fig) -> None:
        fig.set_layout_engine("none")
        ax = fig.subplots(gridspec_kw=dict(left=0.11, right=0.97, bottom=0.14, top=0.88))
        loglog_grid(ax, minor=False)
        ax.xaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_major_locator(LogLocator(numticks=6))
        self._lines, self._opt = {}, {}
        for label, _, _ in self.schemes:
            (line,) = ax.plot(self.dwells, np.ones_like(self.dwells), label=label)
            (mk,) = ax.plot([1.0], [1.0], "o", color=line.get_color(), ms=6)
            self._lines[label], self._opt[label] = line, mk
        self._vline = ax.axvline(100.0, color="k", lw=0.8)
        ax.set_xlim(self.dwells[0], self.dwells[-1])
        ax.set_xlabel("dwell (sampling) time per position T (s)")
        ax.set_ylabel("heading error (arcsec, rms)")
        ax.legend(fontsize=8, loc="upper right")
        self._title = fig.suptitle("", fontsize=9)
        self._ax = ax

    def update(self, *, dwell_s: float = 100.0, arw_deg_sqrt_h: float = 0.005) -> DwellResult:
        """Error curves for ARW N, optimum markers, the dwell marker.

        Parameters
        ----------
        dwell_s : float
            Dwell per position (s).
        arw_deg_sqrt_h : float
            ARW coefficient N (deg/sqrt(h)).

        Returns
        -------
        DwellResult
            Errors at the dwell and the optimum per scheme.
        """
        dwell = check_positive(dwell_s, "dwell_s")
        n = check_positive(arw_deg_sqrt_h, "arw_deg_sqrt_h") * DEG_PER_SQRT_H
        at, best_t, best_e, best_time = {}, {}, {}, {}
        lo, hi = np.inf, 0.0
        for label, line in self._lines.items():
            total = np.sqrt(n**2 * self._arw_coeff[label] + self._rest[label])
            y = from_si(total, "arcsec")
            line.set_ydata(y)
            i = int(np.argmin(total))
            t_opt = nf.parabolic_min(self.dwells, total)
            e_opt = float(np.exp(np.interp(np.log(t_opt), np.log(self.dwells), np.log(total))))
            self._opt[label].set_data([t_opt], [from_si(e_opt, "arcsec")])
            at[label] = float(np.exp(np.interp(np.log(dwell), np.log(self.dwells), np.log(total))))
            best_t[label], best_e[label] = t_opt, e_opt
            best_time[label] = self._n_pos[label] * t_opt + (self._n_pos[label] - 1) * self.gap
            lo, hi = min(lo, float(y[i])), max(hi, float(y.max()))
        self._ax.set_ylim(10.0 ** math.floor(math.log10(lo) - 0.3), 10.0 ** math.ceil(math.log10(hi)))
        self._vline.set_xdata([dwell, dwell])
        self._title.set_text(f"N = {arw_deg_sqrt_h:.3g} °/√h, gap {self.gap:.0f} s between dwells; "
                             f"dots: best dwell of each scheme")
        return DwellResult(dwell, float(arw_deg_sqrt_h), at, best_t, best_e, best_time)

    def dynamic_artists(self) -> list:
        return [*self._lines.values(), *self._opt.values(), self._vline, self._title]

