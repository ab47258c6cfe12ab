"""Pictures of the frames: the body axes (Right-Forward-Up) drawn inside the ENU navigation
frame for given Euler angles, and a pitch/roll/yaw explorer that redraws them in place
(Book §4.2, attitude representations; conventions of :mod:`fogbook.rotation`).

The body frame's axes are the columns of ``C_bn = dcm_from_euler([pitch, roll, yaw])``
(C_bn = C_z(yaw) C_x(pitch) C_y(roll), yaw counter-clockwise from North as in PSINS); a small
flat "aircraft" outline (nose along body forward, wings along body right) makes pitch, roll
and yaw visible at a glance. The ground ring carries the compass points N, E, S, W, and the
dotted line on it is the nose direction projected on the horizontal plane: its angle from North
is the yaw, positive towards West; the compass heading (clockwise from North, 0-360 deg) is
``(-yaw) mod 360``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from ..rotation import dcm_from_euler
from ..units import from_si, to_si
from ..validate import as_array
from .explorer import Explorer, SliderSpec
from .style import new_figure

__all__ = ["BodyAxesArtists", "plot_body_axes", "draw_body_axes", "heading_from_yaw_deg", "FramesResult",
           "FramesExplorer", "FramesWidget", "frames_widget"]

_COMPASS = (("N", (0.0, 1.0)), ("E", (1.0, 0.0)), ("S", (0.0, -1.0)), ("W", (-1.0, 0.0)))
_BODY_LABELS = ("right", "forward", "up")
_BODY_COLOURS = ("tab:red", "tab:green", "tab:blue")
#: the ground ring sits this far below the origin and the view is this low, so that the compass labels
#: project outside the disk (radius 1.1) that the body-axis labels can reach: no label can cover another
_GROUND_Z = -1.9
_RING_LABEL_RADIUS = 1.15
_ELEVATION_DEG = 20.0
_AZIMUTH_DEG = -100.0
#: outline of the "aircraft" in body coordinates (x right, y forward, z up): nose, right wing tip,
#: tail, left wing tip
_OUTLINE_B = np.array([[0.0, 0.9, 0.0], [0.55, -0.35, 0.0], [0.0, -0.15, 0.0], [-0.55, -0.35, 0.0]])
#: tail fin, standing up along body z so that "up" and roll read at a glance from above
_FIN_B = np.array([[0.0, -0.15, 0.0], [0.0, -0.45, 0.5], [0.0, -0.45, 0.0]])
_LIMITS_DEG = {"pitch": 90.0, "roll": 180.0, "yaw": 180.0}


def _euler(euler, name: str = "euler") -> np.ndarray:
    return as_array(euler, name, ndim=1, shape=(3,))


def heading_from_yaw_deg(yaw_deg) -> np.ndarray:
    """Compass heading (deg, clockwise from North, in [0, 360)) from a yaw counter-clockwise from North (deg).

    fogbook's yaw follows PSINS (Yan Gongmin's toolbox): psi measured from North, positive towards
    West. Instruments and many texts quote a heading clockwise from North in 0-360 deg:
    heading = (-psi) mod 360.

    Parameters
    ----------
    yaw_deg : array_like
        Yaw counter-clockwise from North (deg).

    Returns
    -------
    numpy.ndarray
        Heading clockwise from North (deg), in [0, 360).
    """
    yaw = as_array(yaw_deg, "yaw_deg")
    return np.mod(-yaw, 360.0) + 0.0


def _title(euler: np.ndarray) -> str:
    pitch, roll, yaw = from_si(euler, "deg")
    return f"pitch {pitch:+.1f}°, roll {roll:+.1f}°\nyaw {yaw:+.1f}° (counter-clockwise from North)"


@dataclass
class BodyAxesArtists:
    """The matplotlib artists of one body-axes picture, so that it can be updated in place.

    Attributes
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The 3-D axes drawn into.
    axis_lines, axis_labels : list
        The body axes (right, forward, up) and their labels.
    nose_shadow, outline, fin : matplotlib artists
        The vehicle outline's parts and the nose's shadow on the ground.
    reference_labels : list
        The ENU axes' and compass points' labels.
    ring : matplotlib artist
        The compass ring on the ground.
    """

    ax: Any
    axis_lines: list = field(default_factory=list)
    axis_labels: list = field(default_factory=list)
    nose_shadow: Any = None
    outline: Any = None
    fin: Any = None
    reference_labels: list = field(default_factory=list)
    ring: Any = None

    def update(self, euler) -> None:
        """Move the body axes, outline and title to the attitude ``euler``.

        Parameters
        ----------
        euler : (3,) array_like
            ``[pitch, roll, yaw]`` (rad).
        """
        euler = _euler(euler)
        C_bn = dcm_from_euler(euler)
        for k in range(3):
            tip = C_bn[:, k]
            self.axis_lines[k].set_data_3d([0.0, tip[0]], [0.0, tip[1]], [0.0, tip[2]])
            self.axis_labels[k].set_position_3d(1.1 * tip)
        fwd = C_bn[:, 1]
        self.nose_shadow.set_data_3d([0.0, fwd[0]], [0.0, fwd[1]], [_GROUND_Z, _GROUND_Z])
        self.outline.set_verts([_OUTLINE_B @ C_bn.T])
        self.fin.set_verts([_FIN_B @ C_bn.T])
        self.ax.set_title(_title(euler), fontsize=9)

    def body_axes_n(self) -> np.ndarray:
        """The drawn body-axis tips as columns in ENU.

        Returns
        -------
        numpy.ndarray
            (3, 3); equals ``C_bn`` of the last update.
        """
        return np.column_stack([np.array(line.get_data_3d())[:, 1] for line in self.axis_lines])

    def labels(self) -> list:
        """Every text label of the picture (body axes first, then the compass points).

        Returns
        -------
        list of matplotlib.text.Text
            The labels.
        """
        return [*self.axis_labels, *self.reference_labels]


def draw_body_axes(ax, euler) -> BodyAxesArtists:
    """Draw the ENU reference (dashed axes, a compass ring on the ground) and the body axes.

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        The 3-D axes to draw into.
    euler : (3,) array_like
        ``[pitch, roll, yaw]`` (rad).

    Returns
    -------
    BodyAxesArtists
        The artists, for in-place updates.
    """
    artists = BodyAxesArtists(ax=ax)
    for k in range(3):
        tip = np.eye(3)[k]
        ax.plot(*np.column_stack([-tip, tip]), color="0.6", linestyle="--", linewidth=0.8)
    circle = np.linspace(0.0, 2.0 * np.pi, 73)
    (artists.ring,) = ax.plot(np.cos(circle), np.sin(circle), np.full(circle.size, _GROUND_Z), color="0.75",
                              linewidth=0.8)
    for name, (e, n) in _COMPASS:
        artists.reference_labels.append(ax.text(_RING_LABEL_RADIUS * e, _RING_LABEL_RADIUS * n, _GROUND_Z, name,
                                                color="0.3", fontsize=9, ha="center", va="center"))
    for colour, name in zip(_BODY_COLOURS, _BODY_LABELS):
        (line,) = ax.plot([0, 0], [0, 0], [0, 0], color=colour, linewidth=2.4, label=f"body {name}")
        artists.axis_lines.append(line)
        artists.axis_labels.append(ax.text(0, 0, 0, name, color=colour, fontsize=9, ha="center", va="center"))
    (artists.nose_shadow,) = ax.plot([0, 0], [0, 0], [_GROUND_Z, _GROUND_Z], color="tab:green", linestyle=":",
                                     linewidth=1.5)
    artists.outline = Poly3DCollection([_OUTLINE_B], facecolor="tab:orange", edgecolor="k", alpha=0.35)
    artists.fin = Poly3DCollection([_FIN_B], facecolor="tab:purple", edgecolor="k", alpha=0.5)
    ax.add_collection3d(artists.outline)
    ax.add_collection3d(artists.fin)
    ax.set_xlim(-1.2, 1.2)
    ax.set_ylim(-1.2, 1.2)
    ax.set_zlim(_GROUND_Z - 0.1, 1.2)
    ax.set_box_aspect((2.4, 2.4, 1.3 - _GROUND_Z), zoom=1.25)
    ax.set_axis_off()  # the dashed E, N, U lines and the compass ring are the reference (and a 2x faster redraw)
    ax.view_init(elev=_ELEVATION_DEG, azim=_AZIMUTH_DEG)  # a little West of South: East right, North ahead
    artists.update(euler)
    return artists


def plot_body_axes(euler, ax=None):
    """Figure of the body frame (right, forward, up) inside the ENU frame for ``euler`` (rad).

    Parameters
    ----------
    euler : array_like, shape (3,)
        ``[pitch, roll, yaw]`` in rad (:mod:`fogbook.rotation` convention:
        ``C_bn = C_z(yaw) C_x(pitch) C_y(roll)``, yaw counter-clockwise from North).
    ax : matplotlib 3-D Axes, optional
        Draw into this Axes (made with ``projection="3d"``); a new figure otherwise.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If ``ax`` is not a 3-D Axes.
    """
    euler = _euler(euler)
    if ax is None:
        fig, ax = new_figure(figsize=FramesExplorer.figsize, subplot_kw={"projection": "3d"})
    elif getattr(ax, "name", "") != "3d":
        raise ValueError("ax must be a 3-D Axes (created with projection='3d')")
    draw_body_axes(ax, euler)
    return ax.figure


@dataclass(frozen=True)
class FramesResult:
    """What the frames explorer shows.

    Attributes
    ----------
    euler : numpy.ndarray
        The attitude [pitch, roll, yaw] (rad).
    C_bn : numpy.ndarray
        (3, 3) its direction cosine matrix.
    heading_deg : float
        The compass heading, clockwise from North (deg).
    """

    euler: np.ndarray
    C_bn: np.ndarray
    heading_deg: float

    def summary(self) -> str:
        """One line: yaw (PSINS, counter-clockwise) and the equivalent clockwise heading.

        Returns
        -------
        str
            The line.
        """
        yaw = float(from_si(self.euler[2], "deg"))
        return f"yaw {yaw:+.1f}° (counter-clockwise from North) = heading {self.heading_deg:.1f}° (clockwise, 0-360°)"


class FramesExplorer(Explorer):
    """Pitch, roll and yaw sliders (deg) over the body-axes picture (Book §4.2).

    ``update(pitch=, roll=, yaw=)`` moves the artists in place and returns a :class:`FramesResult`;
    the figure is drawn at its display size (``figsize`` x ``dpi`` pixels, the image widget's size).

    Parameters
    ----------
    euler_deg : (3,) array_like
        Initial ``[pitch, roll, yaw]`` (deg): pitch within ±90, roll and yaw within ±180.

    Raises
    ------
    ValueError
        If an initial angle is outside its range.
    """

    figsize = (4.0, 4.8)
    dpi = 90

    def __init__(self, euler_deg=(10.0, 20.0, 30.0)) -> None:
        start = _euler(euler_deg, "euler_deg")
        for value, (name, lim) in zip(start, _LIMITS_DEG.items()):
            if abs(value) > lim:
                raise ValueError(f"euler_deg {name} must be within ±{lim:g} deg, got {value:g}")
        self._start = dict(zip(_LIMITS_DEG, (float(v) for v in start)))
        self.artists: BodyAxesArtists | None = None
        super().__init__()

    def sliders(self) -> dict[str, SliderSpec]:
        symbols = {"pitch": "pitch θ (deg)", "roll": "roll γ (deg)", "yaw": "yaw ψ (deg, CCW)"}
        return {name: SliderSpec(self._start[name], -lim, lim, step=1.0, label=symbols[name], fmt=".0f")
                for name, lim in _LIMITS_DEG.items()}

    def build(self, fig) -> None:
        fig.set_layout_engine("none")
        ax = fig.add_axes((0.0, 0.0, 1.0, 0.92), projection="3d")
        self.artists = draw_body_axes(ax, np.zeros(3))

    def update(self, *, pitch: float, roll: float, yaw: float) -> FramesResult:
        """Move the picture to ``[pitch, roll, yaw]`` (deg).

        Parameters
        ----------
        pitch, roll, yaw : float
            The attitude (deg): pitch within ±90, roll and yaw within ±180.

        Returns
        -------
        FramesResult
            The attitude and heading.

        Raises
        ------
        ValueError
            If an angle is outside its range.
        """
        euler_deg = _euler([pitch, roll, yaw], "euler_deg")
        for value, (name, lim) in zip(euler_deg, _LIMITS_DEG.items()):
            if abs(value) > lim:
                raise ValueError(f"{name} must be within ±{lim:g} deg, got {value:g}")
        euler = to_si(euler_deg, "deg")
        self.artists.update(euler)
        self._project_polygons()
        return FramesResult(euler=euler, C_bn=dcm_from_euler(euler), heading_deg=float(heading_from_yaw_deg(yaw)))

    def describe(self, result: FramesResult) -> str:
        return result.summary()

    def caption_artists(self) -> list:
        """The title (pitch, roll, yaw): the live widget's sliders and text show them.

        Returns
        -------
        list
            The title artist.
        """
        return [self.artists.ax.title]

    def _project_polygons(self) -> None:
        """Project the outline and fin with the current view and give them the depth-sorted z-orders a full
        3-D draw gives (farther first, from just above the axes), so that a blitted frame stacks them as a
        full draw does. Before the first draw there is no projection yet: the full draw does it."""
        ax = self.artists.ax
        if getattr(ax, "M", None) is None:
            return
        offset = max(axis.get_zorder() for axis in (ax.xaxis, ax.yaxis, ax.zaxis)) + 1
        polygons = sorted((self.artists.outline, self.artists.fin), key=lambda c: c.do_3d_projection(), reverse=True)
        for i, polygon in enumerate(polygons):
            polygon.set_zorder(offset + i)

    def dynamic_artists(self) -> list:
        """The body axes, their labels, the nose shadow, outline and fin, in the order a full draw stacks them.

        The reference axes, the compass ring and its labels stay in the cached background (the view never
        changes). With the title shown (the static figure) every frame is a full draw: the 3-D axes place their
        title only when drawn whole.

        Returns
        -------
        list
            The artists (empty with the title shown).
        """
        a = self.artists
        if a.ax.title.get_visible():
            return []
        moving = [*a.axis_lines, a.nose_shadow, a.outline, a.fin, *a.axis_labels]
        return sorted(moving, key=lambda artist: artist.get_zorder())


@dataclass
class FramesWidget:
    """The displayed frames panel.

    Attributes
    ----------
    widget : ipywidgets.Box
        The panel to display.
    sliders : dict
        Name -> slider (deg).
    image : ipywidgets.Image
        The picture.
    explorer : FramesExplorer
        The explorer behind it (its ``figure`` and ``artists`` are properties here too).
    """

    widget: Any
    sliders: dict
    image: Any
    explorer: FramesExplorer

    @property
    def figure(self):
        """The explorer's matplotlib figure."""
        return self.explorer.fig

    @property
    def artists(self) -> BodyAxesArtists:
        """The explorer's :class:`BodyAxesArtists`."""
        return self.explorer.artists

    @property
    def euler(self) -> np.ndarray:
        """Current slider attitude ``[pitch, roll, yaw]`` in rad."""
        return to_si(np.array([self.sliders[k].value for k in _LIMITS_DEG]), "deg")

    def _ipython_display_(self) -> None:
        from IPython.display import display  # lazy: IPython only exists in a kernel

        display(self.widget)


def frames_widget(euler_deg=(10.0, 20.0, 30.0)) -> FramesWidget:
    """Pitch/roll/yaw sliders (degrees) that redraw the body-axes picture in place (one PNG per move).

    ``fw.widget`` is the panel to display; ``fw.sliders["yaw"].value = 45`` redraws.

    Parameters
    ----------
    euler_deg : (3,) array_like
        Initial ``[pitch, roll, yaw]`` (pitch in [-90, 90], roll and yaw in [-180, 180]).

    Returns
    -------
    FramesWidget
        The panel.
    """
    explorer = FramesExplorer(euler_deg)
    box = explorer.widget()
    return FramesWidget(widget=box, sliders=box.sliders, image=box.image, explorer=explorer)
