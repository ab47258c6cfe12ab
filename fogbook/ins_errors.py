"""INS error model in the phi-angle form, ENU navigation frame (Book §4.1; error equations of §3.2, §5.3).

Error definitions (computed minus true):

* attitude error phi = [phi_E, phi_N, phi_U]: the computed navigation frame n' is
  rotated from the true one by phi, ``C_bn_computed = (I - [phi x]) C_bn_true``;
* velocity error dv = v_computed - v_true (ENU, m/s);
* position error dp = [dL, dlambda, dh] (rad, rad, m);
* gyro error eps (body frame, rad/s) and accelerometer error nabla (body frame, m/s^2):
  measured minus true.

State order (:data:`STATE`, named slices ``STATE.phi``, ``.dv``, ``.dpos``, ``.eps``, ``.nabla``)::

    x = [phi_E, phi_N, phi_U, dv_E, dv_N, dv_U, dlat, dlon, dh, eps_x, eps_y, eps_z, nabla_x, nabla_y, nabla_z]

Sign convention: errors are computed minus true, and C_bn_computed = (I - [phi x]) C_bn_true.
At rest (f_n = [0, 0, g]) the f_n x phi term leaks gravity into the level channels as
dv_E' = -g phi_N and dv_N' = +g phi_E. The 9-state model is the first nine states.

Continuous error dynamics (Savage / Yan Gongmin form of the equations the book uses)::

    phi'  = -w_in x phi + dw_in - C_bn eps - C_bn w_g
    dv'   = f_n x phi - (2 w_ie + w_en) x dv + v x (2 dw_ie + dw_en) + dg + C_bn nabla + C_bn w_a
    dL'   = dvN/(R_M+h) - vN dh/(R_M+h)^2
    dlam' = dvE secL/(R_N+h) + vE secL tanL dL/(R_N+h) - vE secL dh/(R_N+h)^2
    dh'   = dvU

with dw_ie = [0, -W sinL dL, W cosL dL] and dw_en the differential of the transport
rate; as usual the radii of curvature R_M, R_N are held constant in the linearisation
(their latitude derivatives change a few position-row entries by well under 1 %), while
the gravity derivatives dg/dL and dg/dh are kept (dg/dh drives the vertical instability). Sensor-error states follow one of three models: random constant (x' = 0),
first-order Gauss-Markov (x' = -x/tau + w) or random walk (x' = w).

Discretisation: Phi = expm(F T); Qd = int_0^T expm(F s) G Qc G' expm(F s)' ds by Van
Loan's method. The named periods of the undamped loops are the Schuler period
2 pi sqrt(R/g) (about 84.4 min), the Foucault period 2 pi/(W sinL) and the Earth
period 2 pi/W (one sidereal day).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import earth
from .earth import POLE_MARGIN, check_enu_latitude
from .filters import check_covariance
from .validate import as_array, as_vectors, check_choice, check_int, check_nonnegative, check_positive

__all__ = [
    "STATE",
    "StateLayout",
    "STATE_NAMES",
    "SensorErrorModel",
    "error_dynamics",
    "noise_input",
    "noise_psd",
    "discretize",
    "expm_small",
    "propagate_covariance",
    "NamedPeriods",
    "named_periods",
    "check_enu_latitude",
    "POLE_MARGIN",
    "ImuErrorSpec",
    "static_covariance",
]

#: state names of the 15-state model (the 9-state model is the first nine)
STATE_NAMES = (
    "phi_E", "phi_N", "phi_U", "dv_E", "dv_N", "dv_U", "dlat", "dlon", "dh",
    "eps_x", "eps_y", "eps_z", "nabla_x", "nabla_y", "nabla_z",
)


class StateLayout:
    """Order of the error state x = [phi, dv, dpos, eps, nabla] as named slices (use :data:`STATE`).

    phi : attitude error [phi_E, phi_N, phi_U] (rad); dv : velocity error [dv_E, dv_N, dv_U] (m/s);
    dpos : position error [dlat, dlon, dh] (rad, rad, m); eps : gyro error (body, rad/s);
    nabla : accelerometer error (body, m/s^2). ``nav`` is the 9-state navigation part,
    ``sensors`` the six sensor-error states; ``index("dlat")`` gives one state's position.
    """

    phi = slice(0, 3)
    dv = slice(3, 6)
    dpos = slice(6, 9)
    eps = slice(9, 12)
    nabla = slice(12, 15)
    nav = slice(0, 9)
    sensors = slice(9, 15)
    names = STATE_NAMES
    __slots__ = ()

    @property
    def size(self) -> int:
        """Number of states of the full model (15)."""
        return len(self.names)

    def index(self, name: str) -> int:
        """Position of the state called ``name`` (one of :attr:`names`).

        Parameters
        ----------
        name : str
            The state's name.

        Returns
        -------
        int
            Its index.
        """
        check_choice(name, "name", self.names)
        return self.names.index(name)

    def indices(self, *names: str) -> list[int]:
        """Positions of several named states, in the order given.

        Parameters
        ----------
        *names : str
            The states' names.

        Returns
        -------
        list of int
            Their indices.
        """
        return [self.index(n) for n in names]


#: the error-state layout shared by the error model, the filters, the studies and the notebooks
STATE = StateLayout()

_MODELS = ("constant", "markov", "random_walk")
_VERTICAL = ("free", "fixed")


@dataclass(frozen=True)
class SensorErrorModel:
    """Model of the gyro and accelerometer error states (Book §3.3/§3.4 compare these models).

    Parameters
    ----------
    gyro : {"constant", "markov", "random_walk"}
        Gyro-error state model.
    gyro_tc : float
        Correlation time (s) of the first-order Markov gyro model.
    accel : {"constant", "markov", "random_walk"}
        Accelerometer-error state model.
    accel_tc : float
        Correlation time (s) of the Markov accelerometer model.

    Raises
    ------
    ValueError
        For an unknown model name, or a Markov model without a finite positive correlation time.
    """

    gyro: str = "constant"
    gyro_tc: float = np.inf
    accel: str = "constant"
    accel_tc: float = np.inf

    def __post_init__(self) -> None:
        check_choice(self.gyro, "gyro", _MODELS)
        check_choice(self.accel, "accel", _MODELS)
        for kind, tc, name in ((self.gyro, self.gyro_tc, "gyro_tc"), (self.accel, self.accel_tc, "accel_tc")):
            if kind == "markov":
                check_positive(tc, name)
                if not np.isfinite(tc):
                    raise ValueError(f"{name} must be finite for the Markov model")

    def diag(self) -> np.ndarray:
        """(6,) diagonal of the sensor-state block of F: -1/tau for Markov states, 0 otherwise.

        Returns
        -------
        numpy.ndarray
            The diagonal (gyro x, y, z, then accelerometer x, y, z).
        """
        g = -1.0 / self.gyro_tc if self.gyro == "markov" else 0.0
        a = -1.0 / self.accel_tc if self.accel == "markov" else 0.0
        return np.array([g, g, g, a, a, a])


def _geometry(lat, h, vel_n):
    lat = float(check_enu_latitude(lat))
    h = float(as_array(h, "h", ndim=0))
    v = as_vectors(vel_n, "vel_n").reshape(3)
    R_M, R_N = earth.radii(lat)
    return lat, h, v, float(R_M) + h, float(R_N) + h


def _gravity_derivatives(lat: float, h: float) -> tuple[float, float]:
    """dg/dL and dg/dh of normal gravity by central differences (g is smooth; error ~1e-10 relative)."""
    dl, dh = 1e-5, 1.0
    g_l = (earth.normal_gravity(lat + dl, h) - earth.normal_gravity(lat - dl, h)) / (2 * dl)
    g_h = (earth.normal_gravity(lat, h + dh) - earth.normal_gravity(lat, h - dh)) / (2 * dh)
    return float(g_l), float(g_h)


def error_dynamics(lat, h=0.0, vel_n=(0.0, 0.0, 0.0), f_n=None, C_bn=None, *, n_states: int = 15,
                   sensors: SensorErrorModel | None = None, vertical: str = "free") -> np.ndarray:
    """Continuous-time error-state matrix F (x' = F x + G w) of the phi-angle model.

    Parameters
    ----------
    lat, h : float
        Latitude (rad) and height (m).
    vel_n : array_like (3,)
        ENU velocity (m/s).
    f_n : array_like (3,), optional
        Specific force in the navigation frame (m/s^2); default the static value [0, 0, g].
    C_bn : array_like (3, 3), optional
        Body-to-navigation DCM (needed for the sensor-error coupling; default identity).
    n_states : {9, 15}
        9: attitude, velocity, position; 15: plus gyro and accelerometer errors.
    sensors : SensorErrorModel, optional
        Models of the sensor-error states (15-state only).
    vertical : {"free", "fixed"}
        "free": the unstable free-inertial vertical channel (real roots
        +-sqrt(2g/R)); "fixed": height and vertical velocity held at their reference
        values (as :func:`fogbook.strapdown.navigate` does with ``vertical="fixed"``),
        so the dv_U and dh rows are zero.

    Returns
    -------
    F : ndarray (n_states, n_states)

    Raises
    ------
    ValueError
        If ``n_states`` is neither 9 nor 15.
    TypeError
        If ``sensors`` is not a SensorErrorModel.
    """
    check_choice(vertical, "vertical", _VERTICAL)
    n_states = check_int(n_states, "n_states")
    if n_states not in (9, 15):
        raise ValueError(f"n_states must be 9 or 15, got {n_states}")
    lat, h, v, RMh, RNh = _geometry(lat, h, vel_n)
    g = float(earth.normal_gravity(lat, h))
    f = np.array([0.0, 0.0, g]) if f_n is None else as_vectors(f_n, "f_n").reshape(3)
    C = np.eye(3) if C_bn is None else as_array(C_bn, "C_bn", shape=(3, 3), ndim=2)
    W = earth.OMEGA_IE
    sL, cL = np.sin(lat), np.cos(lat)
    tL, secL = sL / cL, 1.0 / cL
    vE, vN = v[0], v[1]
    w_ie = np.array([0.0, W * cL, W * sL])
    w_en = np.array([-vN / RMh, vE / RNh, vE * tL / RNh])
    # d(w_ie)/d(pos), d(w_en)/d(v), d(w_en)/d(pos); pos = [dL, dlambda, dh]
    M1 = np.array([[0.0, 0, 0], [-W * sL, 0, 0], [W * cL, 0, 0]])
    Mav = np.array([[0.0, -1 / RMh, 0], [1 / RNh, 0, 0], [tL / RNh, 0, 0]])
    M2 = np.array([[0.0, 0, vN / RMh**2], [0, 0, -vE / RNh**2], [vE * secL**2 / RNh, 0, -vE * tL / RNh**2]])
    skew = _skew
    S = STATE
    F = np.zeros((n_states, n_states))
    F[S.phi, S.phi] = -skew(w_ie + w_en)
    F[S.phi, S.dv] = Mav
    F[S.phi, S.dpos] = M1 + M2
    F[S.dv, S.phi] = skew(f)
    F[S.dv, S.dv] = skew(v) @ Mav - skew(2 * w_ie + w_en)
    dg_dl, dg_dh = _gravity_derivatives(lat, h)
    dgrav = np.zeros((3, 3))
    dgrav[2, 0], dgrav[2, 2] = -dg_dl, -dg_dh          # g_n = [0, 0, -g(L, h)]
    F[S.dv, S.dpos] = skew(v) @ (2 * M1 + M2) + dgrav
    F[S.dpos, S.dv] = np.array([[0.0, 1 / RMh, 0], [secL / RNh, 0, 0], [0, 0, 1]])
    F[S.dpos, S.dpos] = np.array([[0.0, 0, -vN / RMh**2], [vE * secL * tL / RNh, 0, -vE * secL / RNh**2],
                                  [0, 0, 0]])
    if n_states == 15:
        sensors = SensorErrorModel() if sensors is None else sensors
        if not isinstance(sensors, SensorErrorModel):
            raise TypeError(f"sensors must be a SensorErrorModel, got {type(sensors).__name__}")
        F[S.phi, S.eps] = -C
        F[S.dv, S.nabla] = C
        F[S.sensors, S.sensors] = np.diag(sensors.diag())
    if vertical == "fixed":
        F[S.indices("dv_U", "dh"), :] = 0.0
    return F


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def noise_input(C_bn=None, *, n_states: int = 15, vertical: str = "free") -> np.ndarray:
    """Noise-input matrix G for w = [w_g (3), w_a (3), w_eps (3), w_nabla (3)] (15-state) or [w_g, w_a] (9).

    White gyro noise drives phi through -C_bn, white accelerometer noise drives dv through C_bn; w_eps and
    w_nabla drive the sensor-error states directly.

    Parameters
    ----------
    C_bn : (3, 3) array_like, optional
        Body-to-navigation DCM; default identity.
    n_states : {9, 15}
        9: attitude, velocity, position; 15: plus gyro and accelerometer errors.
    vertical : {"free", "fixed"}
        With "fixed" the dv_U row is zero.

    Returns
    -------
    numpy.ndarray
        (n_states, 12) or (9, 6) G.

    Raises
    ------
    ValueError
        If ``n_states`` is neither 9 nor 15.
    """
    check_choice(vertical, "vertical", _VERTICAL)
    n_states = check_int(n_states, "n_states")
    if n_states not in (9, 15):
        raise ValueError(f"n_states must be 9 or 15, got {n_states}")
    C = np.eye(3) if C_bn is None else as_array(C_bn, "C_bn", shape=(3, 3), ndim=2)
    S = STATE
    G = np.zeros((n_states, 12 if n_states == 15 else 6))
    G[S.phi, 0:3] = -C                       # w_g
    G[S.dv, 3:6] = C                         # w_a
    if n_states == 15:
        G[S.eps, 6:9] = np.eye(3)            # w_eps
        G[S.nabla, 9:12] = np.eye(3)         # w_nabla
    if vertical == "fixed":
        G[S.index("dv_U"), :] = 0.0
    return G


def noise_psd(arw: float = 0.0, vrw: float = 0.0, gyro_drive: float = 0.0, accel_drive: float = 0.0, *,
              n_states: int = 15) -> np.ndarray:
    """Diagonal continuous noise PSD Qc for :func:`noise_input`'s w (SI units).

    Parameters
    ----------
    arw : float
        Gyro angle random walk N (rad/sqrt(s)); PSD N^2.
    vrw : float
        Accelerometer velocity random walk (m/s/sqrt(s)); PSD vrw^2.
    gyro_drive, accel_drive : float
        Driving-noise densities of the sensor-error states: for a random walk the
        rate random walk K (rad/s/sqrt(s)); for a Markov state of steady-state sigma s
        and time constant tau, sqrt(2 s^2/tau).
    n_states : {9, 15}
        Size of the model the PSD is for.

    Returns
    -------
    numpy.ndarray
        (12, 12) or (6, 6) diagonal Qc.

    Raises
    ------
    ValueError
        If ``n_states`` is neither 9 nor 15.
    """
    vals = [check_nonnegative(x, name) for x, name in
            ((arw, "arw"), (vrw, "vrw"), (gyro_drive, "gyro_drive"), (accel_drive, "accel_drive"))]
    n_states = check_int(n_states, "n_states")
    if n_states == 9:
        return np.diag(np.repeat(np.square(vals[:2]), 3))
    if n_states != 15:
        raise ValueError(f"n_states must be 9 or 15, got {n_states}")
    return np.diag(np.repeat(np.square(vals), 3))


def expm_small(M) -> np.ndarray:
    """Matrix exponential of a small dense matrix by scaling and squaring with an 18-term Taylor series.

    ``expm(M) = (sum_k (M/2^s)^k / k!)^(2^s)`` with ``||M/2^s||_1 <= 1/2``; the truncation error
    is below 0.5^19/19! ~ 2e-23 relative before squaring. Used instead of scipy.linalg.expm for
    the 30x30 Van Loan matrices, where scipy's Pade solver goes through this machine's threaded
    BLAS solve and costs far more per call than these plain matrix products.

    Parameters
    ----------
    M : (n, n) array_like
        The matrix.

    Returns
    -------
    numpy.ndarray
        expm(M).
    """
    M = as_array(M, "M", ndim=2)
    norm = float(np.max(np.sum(np.abs(M), axis=0))) if M.size else 0.0
    s = max(0, int(np.ceil(np.log2(norm / 0.5)))) if norm > 0.5 else 0
    A = M / 2.0**s
    n = M.shape[0]
    E = np.eye(n)
    term = np.eye(n)
    for k in range(1, 19):
        term = term @ A / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def discretize(F, G, Qc, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Discretise x' = F x + G w (E[w w'] = Qc delta) over ``dt`` by Van Loan's method.

    Parameters
    ----------
    F : (n, n) array_like
        The dynamics.
    G : (n, m) array_like
        The noise input.
    Qc : (m, m) array_like
        The continuous noise PSD.
    dt : float
        The interval (s).

    Returns
    -------
    Phi : ndarray (n, n)
        ``expm(F dt)``.
    Qd : ndarray (n, n)
        ``int_0^dt expm(F s) G Qc G' expm(F s)' ds`` (symmetric).

    Raises
    ------
    ValueError
        If F is not square or G does not have its rows.
    """
    F = as_array(F, "F", ndim=2)
    n = F.shape[0]
    if F.shape != (n, n):
        raise ValueError(f"F must be square, got {F.shape}")
    G = as_array(G, "G", ndim=2)
    if G.shape[0] != n:
        raise ValueError(f"G must have {n} rows, got {G.shape}")
    Qc = as_array(Qc, "Qc", shape=(G.shape[1], G.shape[1]), ndim=2)
    dt = check_positive(dt, "dt")
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -F
    M[:n, n:] = G @ Qc @ G.T
    M[n:, n:] = F.T
    E = expm_small(M * dt)
    Phi = E[n:, n:].T
    Qd = Phi @ E[:n, n:]
    return Phi, 0.5 * (Qd + Qd.T)


def propagate_covariance(Phi, Qd, P0, n_steps: int) -> np.ndarray:
    """Covariance history P_{k+1} = Phi P_k Phi' + Qd for a constant model.

    Parameters
    ----------
    Phi : (n, n) array_like
        The transition.
    Qd : (n, n) array_like
        The discrete process noise.
    P0 : (n, n) array_like
        The initial covariance.
    n_steps : int
        Steps to propagate.

    Returns
    -------
    ndarray (n_steps + 1, n, n)
        P_0 ... P_{n_steps}.
    """
    Phi = as_array(Phi, "Phi", ndim=2)
    n = Phi.shape[0]
    Qd = check_covariance(Qd, "Qd", n, definite=False)
    P0 = check_covariance(P0, "P0", n, definite=False)
    n_steps = check_int(n_steps, "n_steps", minimum=0)
    out = np.empty((n_steps + 1, n, n))
    out[0] = P0
    P = P0
    for k in range(n_steps):
        P = Phi @ P @ Phi.T + Qd
        P = 0.5 * (P + P.T)
        out[k + 1] = P
    return out


@dataclass(frozen=True)
class NamedPeriods:
    """Natural periods of the free-inertial error loops (s) at one latitude.

    Attributes
    ----------
    schuler : float
        2 pi sqrt(R/g) with R = sqrt(R_M R_N) + h (about 84.4 min).
    foucault : float
        2 pi / (W sin L) (modulates the Schuler oscillation; infinite at the equator).
    earth : float
        2 pi / W (one sidereal day, about 23.93 h).
    """

    schuler: float
    foucault: float
    earth: float

    @property
    def schuler_rate(self) -> float:
        """Schuler angular frequency sqrt(g/R) (rad/s)."""
        return 2 * np.pi / self.schuler


def named_periods(lat, h=0.0) -> NamedPeriods:
    """Schuler, Foucault and Earth periods (s) at latitude ``lat`` and height ``h``.

    Parameters
    ----------
    lat : float
        Latitude (rad).
    h : float
        Height (m).

    Returns
    -------
    NamedPeriods
        The three periods (s).
    """
    lat = float(check_enu_latitude(lat))
    h = float(as_array(h, "h", ndim=0))
    R_M, R_N = earth.radii(lat)
    R = float(np.sqrt(R_M * R_N)) + h
    g = float(earth.normal_gravity(lat, h))
    W = earth.OMEGA_IE
    s = abs(np.sin(lat))
    foucault = np.inf if s == 0 else 2 * np.pi / (W * s)
    return NamedPeriods(schuler=2 * np.pi * np.sqrt(R / g), foucault=float(foucault), earth=2 * np.pi / W)


# ----------------------------------------------------------------------------
# sensor-error scenario and its model covariance (the Monte Carlo of the nonlinear mechanization
# is fogbook.studies.ins_errors.monte_carlo)
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ImuErrorSpec:
    """Random sensor and initial errors of a navigation scenario (SI units; sigmas per axis).

    Attributes
    ----------
    gyro_bias : float
        Random-constant gyro bias sigma (rad/s).
    accel_bias : float
        Accelerometer bias sigma (m/s^2).
    arw : float
        Angle random walk (rad/sqrt(s)).
    vrw : float
        Velocity random walk (m/s/sqrt(s)).
    att0 : float or (3,) tuple
        Initial attitude-error sigma (rad; scalar or [E, N, U]).
    vel0 : float
        Initial velocity-error sigma (m/s).

    Raises
    ------
    ValueError
        If a sigma is negative or not finite.
    """

    gyro_bias: float = 0.0
    accel_bias: float = 0.0
    arw: float = 0.0
    vrw: float = 0.0
    att0: float | tuple = 0.0
    vel0: float = 0.0

    def __post_init__(self) -> None:
        for name in ("gyro_bias", "accel_bias", "arw", "vrw", "vel0"):
            check_nonnegative(getattr(self, name), name)
        a = np.broadcast_to(as_array(self.att0, "att0"), (3,))
        if np.any(a < 0):
            raise ValueError("att0 must be >= 0")

    @classmethod
    def from_specs(cls, gyro, accel, *, att0=0.0, vel0: float = 0.0) -> "ImuErrorSpec":
        """The model's sensor errors from the simulator's datasheet specs (one path from datasheet to model).

        ``gyro`` and ``accel`` are a :class:`fogbook.sim.FogSpec` and :class:`fogbook.sim.AccelSpec`
        (read through their SI views ``bias``, ``arw``, ``vrw``): ARW and VRW are taken as they are,
        and the constant biases ``bias_deg_h`` / ``bias_ug`` as the 1-sigma of a random-constant
        (turn-on) bias per axis — how :func:`fogbook.studies.ins_errors.monte_carlo` draws them.
        Terms this model has no state for (bias instability, rate random walk, Markov, ramp,
        quantisation, sinusoid) raise ``ValueError``: use a :class:`SensorErrorModel` with
        :class:`fogbook.integration.IntegrationConfig` for Markov or random-walk states.

        Parameters
        ----------
        gyro : fogbook.sim.FogSpec
            The gyro datasheet.
        accel : fogbook.sim.AccelSpec
            The accelerometer datasheet.
        att0 : float or (3,) array_like
            Initial attitude-error sigma (rad).
        vel0 : float
            Initial velocity-error sigma (m/s).

        Returns
        -------
        ImuErrorSpec
            The model's errors.

        Raises
        ------
        TypeError
            If a spec lacks the SI views.
        ValueError
            If a spec has terms the random-constant model does not represent.
        """
        unmodelled = [name for name in ("bias_instability", "rrw", "markov_sigma", "ramp", "quant")
                      if getattr(gyro, name, 0.0) != 0.0]
        unmodelled += [f"accel {name}" for name in ("bias_instability",) if getattr(accel, name, 0.0) != 0.0]
        if getattr(gyro, "sine_amp_deg_h", 0.0) != 0.0:
            unmodelled.append("sine")
        if unmodelled:
            raise ValueError(f"gyro/accel spec has terms the random-constant error model does not represent: "
                             f"{', '.join(unmodelled)}")
        for obj, name, attrs in ((gyro, "gyro", ("bias", "arw")), (accel, "accel", ("bias", "vrw"))):
            missing = [a for a in attrs if not hasattr(obj, a)]
            if missing:
                raise TypeError(f"{name} must be a sensor spec with SI views {attrs} (a fogbook.sim.FogSpec / "
                                f"AccelSpec); {type(obj).__name__} lacks {', '.join(missing)}")
        return cls(gyro_bias=abs(float(gyro.bias)), accel_bias=abs(float(accel.bias)), arw=float(gyro.arw),
                   vrw=float(accel.vrw), att0=att0, vel0=vel0)

    @property
    def att0_vector(self) -> np.ndarray:
        """(3,) initial attitude sigmas [E, N, U] (rad)."""
        return np.broadcast_to(np.asarray(self.att0, float), (3,)).copy()

    def initial_covariance(self) -> np.ndarray:
        """(15, 15) diagonal P0: attitude, velocity, position (0), gyro and accelerometer biases.

        Returns
        -------
        numpy.ndarray
            P0 in the :data:`STATE` order.
        """
        d = np.zeros(STATE.size)
        d[STATE.phi] = self.att0_vector**2
        d[STATE.dv] = self.vel0**2
        d[STATE.eps] = self.gyro_bias**2
        d[STATE.nabla] = self.accel_bias**2
        return np.diag(d)

    def noise_psd(self) -> np.ndarray:
        """(12, 12) Qc for :func:`noise_input` (white ARW and VRW; bias states random constants).

        Returns
        -------
        numpy.ndarray
            The diagonal Qc.
        """
        return noise_psd(self.arw, self.vrw)


def static_covariance(lat, C_bn, spec: ImuErrorSpec, duration: float, step: float, *, h: float = 0.0,
                      vertical: str = "fixed") -> tuple[np.ndarray, np.ndarray]:
    """Error covariance of a static INS predicted by the 15-state model (Book §2.5 uses this for ARW).

    Parameters
    ----------
    lat : float
        Latitude (rad).
    C_bn : (3, 3) array_like
        Body attitude.
    spec : ImuErrorSpec
        The sensor and initial errors.
    duration : float
        Time span (s).
    step : float
        Propagation step (s).
    h : float
        Height (m).
    vertical : {"free", "fixed"}
        Vertical channel of the model.

    Returns
    -------
    t : (n+1,) numpy.ndarray
        0, step, ... (s).
    P : (n+1, 15, 15) numpy.ndarray
        The covariances.

    Raises
    ------
    TypeError
        If ``spec`` is not an ImuErrorSpec.
    """
    if not isinstance(spec, ImuErrorSpec):
        raise TypeError(f"spec must be an ImuErrorSpec, got {type(spec).__name__}")
    duration = check_positive(duration, "duration")
    step = check_positive(step, "step")
    F = error_dynamics(lat, h, C_bn=C_bn, vertical=vertical)
    G = noise_input(C_bn, vertical=vertical)
    Phi, Qd = discretize(F, G, spec.noise_psd(), step)
    n = int(round(duration / step))
    P0 = spec.initial_covariance()
    if vertical == "fixed":
        dv_up = STATE.index("dv_U")
        P0[dv_up, dv_up] = 0.0
    return step * np.arange(n + 1), propagate_covariance(Phi, Qd, P0, n)
