"""Wind: mean speed, NORSOK gusts, Froude scaling, and the wind load on the hull.

Three pieces, each usable alone:

* :class:`WindParams` / :class:`Wind` -- the wind at the vessel as a function of
  time, ``Wind.speed_direction(t) -> (V_w, beta_w)``: a constant mean speed
  ``U10`` or ``U10`` plus gusts synthesised from the NORSOK N-003 / DNV-RP-C205
  §2.3 (Frøya) spectrum, switched on at an onset time.
* :class:`WindageParams` and the pure function :func:`wind_load` -- the load
  ``(X, Y, N)`` of that wind on the hull from the *relative* wind (Fossen 2021,
  §10.1) with Blendermann's (1994) coefficients.
* :class:`CurrentParams`, :func:`current_velocity_ned`,
  :func:`relative_velocity` and :func:`current_load` -- an optional constant
  current that acts through the relative velocity ``nu_r = nu - R(psi)^T v_c``
  (Fossen 2021, §10.3).

Conventions
-----------
NED frame, x north, y east, heading ``psi`` from north towards east. Body frame
x forward, y starboard. ``direction_from`` is the meteorological direction the
wind comes *from*, in degrees (180 = from the south). ``beta_w`` is Fossen's
direction the wind blows *to*, in radians: ``beta_w = radians(direction_from) - pi``
wrapped to (-pi, pi], so wind from the south has ``beta_w = 0`` (blowing north).
Currents use the oceanographic convention, the direction they flow *to*.

Hot path
--------
:meth:`Wind.speed_direction` and :func:`wind_load` are called in the ODE
right-hand side. Both use :mod:`math` on Python floats only; the gust series is
precomputed at construction on a uniform grid and interpolated linearly by index
``i = int(t / dt)`` (O(1)). Measured cost: see ``benchmarks/bench_wind.py``.

The thesis's wind (Steinsvik 2019, §5.1): from the south, ``U10 = 2.7 m/s`` at
model scale, switched on as a step at 180 s while the vessel is at the quay,
NORSOK spectrum named but "gust is not implemented, neither is variation of the
wind direction" -- i.e. a constant wind. Hence the defaults here:
``spectrum='none'``, ``onset_mode='step'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from docking.errors import (
    ConfigError,
    check_choice,
    check_nonnegative,
    check_positive,
    check_range,
)

__all__ = [
    "shelter_factor",
    "quay_current",
    "SHELTER_MIN",
    "SHELTER_DECAY",
    "RHO_AIR",
    "WindParams",
    "Wind",
    "norsok_spectrum",
    "WindageParams",
    "CS3_WINDAGE",
    "wind_load",
    "wind_coefficients",
    "calibrate_windage",
    "CurrentParams",
    "current_velocity_ned",
    "relative_velocity",
    "current_load",
    "plot_wind_loads",
]

#: Density of air at 20 °C, kg/m³ (Fossen 2021, §10.1; Blendermann 1994).
RHO_AIR = 1.224

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi

#: Largest gust grid we agree to build (samples); guards against a typo in duration/dt.
_MAX_GRID = 20_000_000


def _wrap_pi(a):
    """Wrap an angle in rad to (-pi, pi]."""
    a = math.fmod(a + math.pi, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - math.pi


# --------------------------------------------------------------------------- spectrum


def norsok_spectrum(f, U0, z=10.0):
    """NORSOK N-003 / DNV-RP-C205 §2.3.2.14 (Frøya) wind spectrum.

    ``S(f) = 320 (U0/10)^2 (z/10)^0.45 / (1 + f~^n)^(5/(3n))`` with
    ``f~ = 172 f (z/10)^(2/3) (U0/10)^(-0.75)`` and ``n = 0.468``.

    Parameters
    ----------
    f : float or ndarray
        Frequency, Hz (full scale). Must be > 0.
    U0 : float
        1-hour mean wind speed at 10 m above sea level, m/s (full scale).
    z : float, optional
        Height above sea level, m (default 10 m, the height U10 refers to).

    Returns
    -------
    float or ndarray
        One-sided power spectral density of the longitudinal gust component,
        m²/s² per Hz = m²/s.
    """
    n = 0.468
    f = np.asarray(f, dtype=float)
    ft = 172.0 * f * (z / 10.0) ** (2.0 / 3.0) * (U0 / 10.0) ** (-0.75)
    return 320.0 * (U0 / 10.0) ** 2 * (z / 10.0) ** 0.45 / (1.0 + ft ** n) ** (5.0 / (3.0 * n))


# --------------------------------------------------------------------------- wind in time


@dataclass(frozen=True)
class WindParams:
    """Parameters of the wind at the vessel. Validated at construction.

    Parameters
    ----------
    speed : float
        ``U10``, 1-hour mean wind speed at 10 m, m/s, **at the vessel's scale**
        (thesis §5.1: 2.7 m/s for the 1:30 model Cybership 3, i.e. 14.8 m/s full
        scale). Range [0, 60/sqrt(scale)] m/s (60 m/s full scale, beyond any
        docking weather and the Frøya spectrum's data).
    direction_from : float
        Direction the wind comes from, degrees, meteorological (0 = from north,
        90 = from east, 180 = from south; thesis §5.1 uses 180). Range [-360, 360].
    onset : float
        Time the wind is switched on, s (model/vessel time; thesis §5.1: 180 s).
        Before it the wind speed is 0. Range >= 0.
    onset_mode : {'step', 'ramp'}
        'step' (thesis, default): full wind from ``onset`` on; this makes the
        flow map discontinuous in t at ``onset`` -- put a time event there.
        'ramp': the speed rises linearly from 0 to its value over ``ramp_time``.
    ramp_time : float
        Ramp duration, s, > 0 (used only with ``onset_mode='ramp'``; default
        10 s, assumed: a few surge time constants shorter than the 100 s at quay).
    spectrum : {'none', 'norsok'}
        'none' (default, the thesis's constant wind) or 'norsok' (Frøya
        spectrum gusts on the longitudinal speed; direction stays constant).
    seed : int
        Seed of ``numpy.random.default_rng`` for the gust phases, >= 0.
    duration : float
        Length of the gust record, s at the vessel's scale, > 0 (default
        1000 s covers the thesis runs of about 500-600 s). The series is
        periodic with this period (to grid rounding) and wraps beyond it.
    scale : float
        Froude scale factor lambda of the vessel, in [1, 1000] (1 = full scale;
        default 30 = Cybership 3, thesis App. B). Gusts are synthesised at full
        scale, ``U0 = speed*sqrt(scale)``, and mapped back, ``t_m = t_f/sqrt(scale)``,
        ``u_m = u_f/sqrt(scale)``, so the model sees Froude-scaled gust frequencies.
    f_max : float
        Highest gust frequency, Hz, **full scale** (default 0.5 Hz, i.e. 2.7 Hz at
        1:30). Assumed, because the vessel's low-frequency dynamics (time
        constants M_ii/D_ii >= 1.9 s model, 10 s full) pass nothing above it;
        the Frøya spectrum holds 12 % of its variance there (U0 = 14.8 m/s), and 2.6 %
        below the lowest resolved frequency 1/T_f (defaults at 1:30).
        Must satisfy ``f_max <= 0.2/dt`` (>= 5 grid samples per shortest period).
    dt : float
        Gust grid spacing, s, **full scale** (default 0.1 s = 0.018 s at 1:30;
        20 samples per period at f_max, linear-interpolation amplitude error
        <= (pi/10)^2/8 = 1.2 % at f_max, far less below).
    z : float
        Height the gust spectrum is evaluated at, m full scale, default 10
        (the height U10 refers to; DNV-RP-C205 §2.3). Range (0, 200].

    Notes
    -----
    Frequency band and count: ``f_i = i/T_f``, ``i = 1 .. floor(f_max*T_f)``,
    ``T_f = N_t*dt`` the full-scale record length (``N_t = ceil(duration*sqrt(scale)/dt)``).
    The lowest frequency is the lowest that the record can hold without
    repeating; the spacing ``1/T_f`` makes the sum of cosines exactly periodic on
    the grid and lets it be evaluated exactly by one inverse FFT. For the
    defaults at 1:30: T_f = 5477.3 s, 2738 components, 54 773 grid points.
    """

    speed: float = 0.0
    direction_from: float = 180.0
    onset: float = 0.0
    onset_mode: str = "step"
    ramp_time: float = 10.0
    spectrum: str = "none"
    seed: int = 0
    duration: float = 1000.0
    scale: float = 30.0
    f_max: float = 0.5
    dt: float = 0.1
    z: float = 10.0

    def __post_init__(self):
        p = "wind."
        scale = check_range(p + "scale", self.scale, 1.0, 1000.0)
        object.__setattr__(self, "scale", scale)
        vmax = 60.0 / math.sqrt(scale)
        object.__setattr__(self, "speed", check_range(p + "speed", self.speed, 0.0, vmax, "m/s"))
        object.__setattr__(
            self, "direction_from", check_range(p + "direction_from", self.direction_from, -360.0, 360.0, "deg")
        )
        object.__setattr__(self, "onset", check_nonnegative(p + "onset", self.onset, "s"))
        check_choice(p + "onset_mode", self.onset_mode, ("step", "ramp"))
        object.__setattr__(self, "ramp_time", check_positive(p + "ramp_time", self.ramp_time, "s"))
        check_choice(p + "spectrum", self.spectrum, ("none", "norsok"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ConfigError(p + "seed", f"must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "duration", check_positive(p + "duration", self.duration, "s"))
        dt = check_positive(p + "dt", self.dt, "s (full scale)")
        object.__setattr__(self, "dt", dt)
        object.__setattr__(
            # the bound carries a relative slack of 1e-12: dt = 0.2/f_max computed by the caller can
            # round f_max above 0.2/dt by one ulp
            self, "f_max", check_range(p + "f_max", self.f_max, 1e-6, 0.2 / dt * (1.0 + 1e-12),
                                       "Hz (full scale), <= 0.2/dt")
        )
        object.__setattr__(self, "z", check_range(p + "z", self.z, 1e-3, 200.0, "m"))
        if self.spectrum == "norsok":
            n_t = self.grid_size
            if n_t > _MAX_GRID:
                raise ConfigError(
                    p + "duration",
                    f"gust grid of {n_t} samples exceeds {_MAX_GRID}; shorten duration or raise dt",
                )
            if math.floor(self.f_max * n_t * dt) < 1:
                raise ConfigError(
                    p + "f_max",
                    f"must be >= 1/T_f = {1.0 / (n_t * dt):.3g} Hz (full scale) so the band holds a component",
                )

    # derived, full scale ---------------------------------------------------------
    @property
    def sqrt_scale(self):
        """sqrt(lambda): the Froude factor of time and speed."""
        return math.sqrt(self.scale)

    @property
    def full_scale_speed(self):
        """U0 = U10 * sqrt(lambda), m/s at full scale."""
        return self.speed * self.sqrt_scale

    @property
    def grid_size(self):
        """Number N_t of full-scale grid intervals over one gust period."""
        return max(1, math.ceil(self.duration * self.sqrt_scale / self.dt - 1e-9))

    @property
    def beta_w(self):
        """Direction the wind blows to, rad in (-pi, pi] (Fossen's beta_w)."""
        return _wrap_pi(math.radians(self.direction_from) - math.pi)


def synthesise_gusts(U0, T_steps, dt, f_max, seed, z=10.0):
    """Full-scale NORSOK gust series by the random-phase method on a uniform grid.

    ``u(t_k) = U0 + sum_i sqrt(2 S(f_i) df) cos(2 pi f_i t_k + phi_i)``,
    ``f_i = i df``, ``df = 1/(T_steps*dt)``, ``i = 1..floor(f_max/df)``,
    ``phi_i ~ U[0, 2 pi)`` from ``numpy.random.default_rng(seed)``; evaluated
    exactly at ``t_k = k dt`` by an inverse FFT.

    Parameters
    ----------
    U0 : float
        Mean speed (1-hour, 10 m), m/s, full scale.
    T_steps : int
        Grid intervals in one period.
    dt : float
        Grid spacing, s, full scale.
    f_max : float
        Highest component frequency, Hz, full scale.
    seed : int
        Seed for the phases.
    z : float
        Height, m.

    Returns
    -------
    t : ndarray, shape (T_steps + 1,)
        Times, s, ``k*dt``; the last sample closes the period.
    u : ndarray, shape (T_steps + 1,)
        Wind speed, m/s; ``u[-1] == u[0]``.
    f : ndarray
        Component frequencies, Hz.
    a : ndarray
        Component amplitudes, m/s.
    phi : ndarray
        Component phases, rad.
    """
    n_t = int(T_steps)
    df = 1.0 / (n_t * dt)
    n_c = int(math.floor(f_max / df + 1e-9))
    n_c = min(n_c, (n_t - 1) // 2)  # stay strictly below Nyquist (guaranteed by f_max <= 0.2/dt)
    f = df * np.arange(1, n_c + 1)
    a = np.sqrt(2.0 * norsok_spectrum(f, U0, z) * df) if U0 > 0 else np.zeros(n_c)
    phi = np.random.default_rng(seed).uniform(0.0, _TWO_PI, n_c)
    c = np.zeros(n_t, dtype=complex)
    c[1 : n_c + 1] = a * np.exp(1j * phi)
    u = np.empty(n_t + 1)
    u[:n_t] = U0 + n_t * np.fft.ifft(c).real
    u[n_t] = u[0]
    t = dt * np.arange(n_t + 1)
    return t, u, f, a, phi


class Wind:
    """The wind at the vessel in time, built once from :class:`WindParams`.

    Parameters
    ----------
    params : WindParams
        Validated parameters (a mapping of the same keys is accepted too).

    Attributes
    ----------
    params : WindParams
    beta_w : float
        Direction the wind blows to, rad (constant).
    t_grid, u_grid : ndarray or None
        The gust series at the vessel's scale (s, m/s); None for 'none'.
    t_full, u_full : ndarray or None
        The same series at full scale before Froude mapping.
    frequencies, amplitudes, phases : ndarray or None
        Full-scale components (Hz, m/s, rad).

    Examples
    --------
    >>> w = Wind(WindParams(speed=2.7, direction_from=180.0, onset=180.0))
    >>> w.speed_direction(100.0)
    (0.0, 0.0)
    >>> w.speed_direction(200.0)
    (2.7, 0.0)
    """

    def __init__(self, params=None):
        if params is None:
            params = WindParams()
        elif isinstance(params, dict):
            params = WindParams(**params)
        elif not isinstance(params, WindParams):
            raise ConfigError("wind", f"must be WindParams or a mapping, got {type(params).__name__}")
        self.params = params
        self.beta_w = params.beta_w
        self.t_grid = self.u_grid = self.t_full = self.u_full = None
        self.frequencies = self.amplitudes = self.phases = None
        s = params.sqrt_scale
        if params.spectrum == "norsok":
            t_f, u_f, f, a, phi = synthesise_gusts(
                params.full_scale_speed, params.grid_size, params.dt, params.f_max, params.seed, params.z
            )
            self.t_full, self.u_full = t_f, u_f
            self.frequencies, self.amplitudes, self.phases = f, a, phi
            self.t_grid = t_f / s
            self.u_grid = u_f / s
            self.dt_model = params.dt / s
        self.speed_direction = self._build_speed_direction()

    @property
    def onset(self):
        """Onset time, s: the flow map is discontinuous here for a step onset."""
        return self.params.onset

    @property
    def period(self):
        """Period of the gust series at the vessel's scale, s (inf for 'none')."""
        if self.t_grid is None:
            return math.inf
        return float(self.t_grid[-1])

    def _build_speed_direction(self):
        p = self.params
        beta = float(self.beta_w)
        onset = float(p.onset)
        ramp = p.onset_mode == "ramp"
        inv_ramp = 1.0 / p.ramp_time
        t_ramp_end = onset + p.ramp_time
        if p.spectrum == "none":
            U = float(p.speed)
            if not ramp:

                def speed_direction(t):
                    if t < onset:
                        return (0.0, beta)
                    return (U, beta)

            else:

                def speed_direction(t):
                    if t < onset:
                        return (0.0, beta)
                    if t < t_ramp_end:
                        return (U * (t - onset) * inv_ramp, beta)
                    return (U, beta)

        else:
            # C1 cubic Hermite (Catmull-Rom) between grid points: exact at the nodes, with a
            # continuous derivative, so an adaptive ODE solver is not forced to small steps by a
            # kink in the forcing at every grid point (linear interpolation's cost). Over one
            # period its integral equals the trapezoid sum of the nodes (the tangent terms telescope).
            g = self.u_grid
            n = len(g) - 1
            gp = np.asarray(g[:n], dtype=float)          # one period (the grid is periodic, g[n] = g[0])
            m = 0.5 * (np.roll(gp, -1) - np.roll(gp, 1))
            g1 = np.roll(gp, -1)
            m1 = np.roll(m, -1)
            ca = gp.tolist()
            cb = m.tolist()
            cc = (3.0 * (g1 - gp) - 2.0 * m - m1).tolist()
            cd = (2.0 * (gp - g1) + m + m1).tolist()
            inv_dt = 1.0 / (self.params.dt / self.params.sqrt_scale)

            def speed_direction(t):
                if t < onset:
                    return (0.0, beta)
                x = t * inv_dt
                i = int(x)
                fr = x - i
                if i >= n:
                    i %= n
                v = ca[i] + fr * (cb[i] + fr * (cc[i] + fr * cd[i]))
                if ramp and t < t_ramp_end:
                    v *= (t - onset) * inv_ramp
                return (v, beta)

        speed_direction.__doc__ = """Wind speed and direction at time t.

        Parameters
        ----------
        t : float
            Time, s (vessel scale).

        Returns
        -------
        V_w : float
            Wind speed, m/s (0 before onset).
        beta_w : float
            Direction the wind blows to, rad.
        """
        return speed_direction

    def load(self, t, psi, u, v, windage):
        """Wind load on the hull at time t: ``wind_load(*speed_direction(t), psi, u, v, windage)``."""
        V, b = self.speed_direction(t)
        return wind_load(V, b, psi, u, v, windage)


# --------------------------------------------------------------------------- loads


@dataclass(frozen=True)
class WindageParams:
    """Windage of a hull and its Blendermann (1994) coefficients.

    Parameters
    ----------
    A_Fw : float
        Frontal projected area above water, m², > 0.
    A_Lw : float
        Lateral projected area above water, m², > 0.
    L_oa : float
        Length overall, m, > 0.
    s_L : float
        Longitudinal position of the centroid of ``A_Lw`` from the body origin,
        m, positive forward; |s_L| <= L_oa/2.
    CD_t : float
        Transverse drag coefficient (Blendermann 1994, Table 2), in (0, 2].
    CD_lAF_head, CD_lAF_stern : float
        Longitudinal drag coefficient referred to A_Fw for head (|gamma| <= 90°)
        and stern wind, in (0, 2].
    delta : float
        Cross-force parameter, in [0, 1].
    rho_a : float
        Air density, kg/m³, in (0, 2]; default :data:`RHO_AIR`.
    name : str
        Label.

    Defaults are Blendermann's offshore supply vessel row (Blendermann 1994;
    Fossen 2021, §10.1.2): CD_t 0.90, CD_lAF 0.55 / 0.80, delta 0.55.
    """

    A_Fw: float
    A_Lw: float
    L_oa: float
    s_L: float = 0.0
    CD_t: float = 0.90
    CD_lAF_head: float = 0.55
    CD_lAF_stern: float = 0.80
    delta: float = 0.55
    rho_a: float = RHO_AIR
    name: str = ""
    # precomputed for wind_load
    _k: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        p = "windage."
        a_f = check_positive(p + "A_Fw", self.A_Fw, "m^2")
        a_l = check_positive(p + "A_Lw", self.A_Lw, "m^2")
        L = check_positive(p + "L_oa", self.L_oa, "m")
        s_l = check_range(p + "s_L", self.s_L, -0.5 * L, 0.5 * L, "m (|s_L| <= L_oa/2)")
        cdt = check_range(p + "CD_t", self.CD_t, 1e-6, 2.0)
        cdh = check_range(p + "CD_lAF_head", self.CD_lAF_head, 1e-6, 2.0)
        cds = check_range(p + "CD_lAF_stern", self.CD_lAF_stern, 1e-6, 2.0)
        dl = check_range(p + "delta", self.delta, 0.0, 1.0)
        rho = check_range(p + "rho_a", self.rho_a, 1e-6, 2.0, "kg/m^3")
        for name, val in (
            ("A_Fw", a_f), ("A_Lw", a_l), ("L_oa", L), ("s_L", s_l), ("CD_t", cdt),
            ("CD_lAF_head", cdh), ("CD_lAF_stern", cds), ("delta", dl), ("rho_a", rho),
        ):
            object.__setattr__(self, name, val)
        r = a_f / a_l
        # den = 1 - 0.5 delta (1 - CD_lAF r / CD_t) sin^2(2 gamma) = 1 - e * sin^2(2 gamma)
        e_head = 0.5 * dl * (1.0 - cdh * r / cdt)
        e_stern = 0.5 * dl * (1.0 - cds * r / cdt)
        object.__setattr__(
            self,
            "_k",
            (0.5 * rho, a_f, a_l, a_l * L, s_l / L, cdt, cdh, cds, e_head, e_stern),
        )

    def replace(self, **changes):
        """A copy with some fields changed (validated again)."""
        kw = {k: getattr(self, k) for k in (
            "A_Fw", "A_Lw", "L_oa", "s_L", "CD_t", "CD_lAF_head", "CD_lAF_stern", "delta", "rho_a", "name")}
        kw.update(changes)
        return WindageParams(**kw)


#: Cybership 3 (1:30 PSV, thesis App. B: L_oa = 2.275 m), windage areas calibrated
#: by :func:`calibrate_windage` so that at U10 = 2.7 m/s, vessel at rest, the peak
#: loads over heading are |X| = 1.05 N and |Y| = 0.95 N -- the thesis's Figure 5.4
#: ("below 1 N in y, just above 1 N in x"). s_L = 0.05 L_oa forward, assumed
#: because a PSV's deckhouse sits forward (it only shapes N, not X or Y; verify
#: against Blendermann's Table 2). See the module docs of calibrate_windage for
#: what the calibrated areas mean physically.
CS3_WINDAGE = WindageParams(
    A_Fw=0.2942, A_Lw=0.2366, L_oa=2.275, s_L=0.05 * 2.275, name="cs3"
)


def wind_load(V_w, beta_w, psi, u, v, params):
    """Wind force and moment on the hull from the relative wind.

    Fossen (2021, §10.1): ``u_rw = u - V_w cos(beta_w - psi)``,
    ``v_rw = v - V_w sin(beta_w - psi)``, ``gamma_rw = -atan2(v_rw, u_rw)``,
    ``tau_w = 1/2 rho_a V_rw^2 [C_X A_Fw, C_Y A_Lw, C_N A_Lw L_oa]`` with
    Blendermann (1994): ``C_X = -CD_lAF cos(g)/den``, ``C_Y = CD_t sin(g)/den``,
    ``den = 1 - delta/2 (1 - CD_l/CD_t) sin^2(2g)``, ``CD_l = CD_lAF A_Fw/A_Lw``,
    ``C_N = [s_L/L_oa - 0.18 (|g| - pi/2)] C_Y``.

    The lever term uses ``|g|`` so that C_N is odd in g (Blendermann states it
    for 0 <= g <= pi; MSS's ``(g - pi/2)`` is wrong on the port side).
    Signs: head wind (g = 0) gives X < 0 (pushed astern); wind from starboard
    gives g = -pi/2 and Y < 0 (pushed to port, downwind); wind on the starboard
    bow with the centre of pressure forward gives N < 0 (bow pushed to port).

    Parameters
    ----------
    V_w : float
        True wind speed, m/s.
    beta_w : float
        Direction the wind blows to, rad, NED.
    psi : float
        Heading, rad.
    u, v : float
        Surge and sway velocity over ground (or relative to the current: the
        air does not care), m/s.
    params : WindageParams
        Hull windage.

    Returns
    -------
    X, Y : float
        Body-frame wind force, N.
    N : float
        Wind yaw moment about the body origin, N m.
    """
    q, a_f, a_l, a_ll, sl, cdt, cdh, cds, e_h, e_s = params._k
    d = beta_w - psi
    u_rw = u - V_w * math.cos(d)
    v_rw = v - V_w * math.sin(d)
    V2 = u_rw * u_rw + v_rw * v_rw
    if V2 == 0.0:
        return (0.0, 0.0, 0.0)
    Vr = math.sqrt(V2)
    cg = u_rw / Vr  # cos(gamma)
    sg = -v_rw / Vr  # sin(gamma), gamma = -atan2(v_rw, u_rw)
    s2 = 2.0 * sg * cg  # sin(2 gamma)
    if cg >= 0.0:
        cdl, e = cdh, e_h
    else:
        cdl, e = cds, e_s
    qV = q * V2 / (1.0 - e * s2 * s2)
    Y = qV * cdt * sg * a_l
    ag = math.atan2(abs(sg), cg)  # |gamma| in [0, pi]
    return (-qV * cdl * cg * a_f, Y, (sl - 0.18 * (ag - _HALF_PI)) * Y * a_ll / a_l)


def wind_coefficients(gamma, params):
    """Blendermann coefficients ``(C_X, C_Y, C_N)`` at relative wind angle(s) gamma (rad).

    Vectorised companion of :func:`wind_load` for plots and calibration.
    """
    g = np.asarray(gamma, dtype=float)
    cg, sg = np.cos(g), np.sin(g)
    head = cg >= 0.0
    cdl = np.where(head, params.CD_lAF_head, params.CD_lAF_stern)
    CDl = cdl * params.A_Fw / params.A_Lw
    den = 1.0 - 0.5 * params.delta * (1.0 - CDl / params.CD_t) * np.sin(2.0 * g) ** 2
    CX = -cdl * cg / den
    CY = params.CD_t * sg / den
    ag = np.abs(np.arctan2(sg, cg))
    CN = (params.s_L / params.L_oa - 0.18 * (ag - _HALF_PI)) * CY
    return CX, CY, CN


def calibrate_windage(U, X_peak, Y_peak, base, n_gamma=72001, iterations=50):
    """Windage areas that give the wanted peak loads over heading.

    Solves for ``A_Fw, A_Lw`` such that, for a vessel at rest in a wind of
    speed ``U``, ``max_gamma |X| = X_peak`` and ``max_gamma |Y| = Y_peak``.
    Because ``CD_l = CD_lAF A_Fw/A_Lw`` enters ``den``, the coefficients depend
    on the area ratio; a fixed-point iteration on the ratio converges in a few
    steps (the dependence is weak).

    Parameters
    ----------
    U : float
        Wind speed, m/s.
    X_peak, Y_peak : float
        Wanted peak |X| and |Y|, N.
    base : WindageParams
        Supplies L_oa, s_L, the coefficients and rho_a (its areas are the
        starting guess).
    n_gamma : int
        Points on [-pi, pi] to take the maxima on.
    iterations : int
        Fixed-point iterations.

    Returns
    -------
    WindageParams
        ``base`` with the calibrated areas.

    Notes
    -----
    For Cybership 3 at U10 = 2.7 m/s with the thesis's Figure 5.4 peaks
    (1.05 N, 0.95 N) this gives A_Fw = 0.2942 m², A_Lw = 0.2366 m². The lateral
    area is plausible for a 2.275 m hull (mean height 0.10 m above water); the
    frontal area is not: it exceeds the lateral one and would need 0.67 m of
    height over the 0.437 m beam. MCSim's model-ship wind model evidently
    scales differently (likely forces Froude-scaled from the full-scale PSV);
    we reproduce its loads, not its geometry.
    """
    q = 0.5 * base.rho_a * U * U
    g = np.linspace(-math.pi, math.pi, n_gamma)
    w = base
    for _ in range(iterations):
        CX, CY, _ = wind_coefficients(g, w)
        a_f = X_peak / (q * np.max(np.abs(CX)))
        a_l = Y_peak / (q * np.max(np.abs(CY)))
        w_new = w.replace(A_Fw=a_f, A_Lw=a_l)
        if abs(a_f - w.A_Fw) < 1e-12 and abs(a_l - w.A_Lw) < 1e-12:
            return w_new
        w = w_new
    return w


# --------------------------------------------------------------------------- current


@dataclass(frozen=True)
class CurrentParams:
    """A constant, uniform current.

    Parameters
    ----------
    speed : float
        Current speed, m/s at the vessel's scale, in [0, 5] m/s (assumed bound:
        5 m/s is beyond any tidal current at full scale).
    direction_to : float
        Direction the current flows **to**, degrees (oceanographic convention,
        0 = towards north), in [-360, 360].
    """

    speed: float = 0.0
    direction_to: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "speed", check_range("current.speed", self.speed, 0.0, 5.0, "m/s"))
        object.__setattr__(
            self, "direction_to", check_range("current.direction_to", self.direction_to, -360.0, 360.0, "deg")
        )

    def velocity_ned(self):
        """``(v_cN, v_cE)``, m/s: see :func:`current_velocity_ned`."""
        return current_velocity_ned(self.speed, self.direction_to)


def current_velocity_ned(speed, direction_to):
    """Current velocity in NED, ``v_c = V_c [cos beta_c, sin beta_c]``.

    Parameters
    ----------
    speed : float
        Current speed, m/s.
    direction_to : float
        Direction it flows to, degrees (0 = north, 90 = east).

    Returns
    -------
    (v_cN, v_cE) : tuple of float
        North and east components, m/s.
    """
    b = math.radians(direction_to)
    return (speed * math.cos(b), speed * math.sin(b))


def relative_velocity(u, v, psi, v_cN, v_cE):
    """Body velocity relative to the water, ``nu_r = nu - R(psi)^T v_c`` (Fossen 2021, §10.3).

    For an irrotational, constant current the vessel model becomes
    ``M nu_r' + D nu_r = tau + tau_wind`` with ``eta' = R(psi) nu`` (the linear
    model; ``M`` includes added mass, ``C_RB`` terms vanish in 3 DOF as
    ``C_RB(nu) nu = C_RB(nu_r) nu_r`` plus terms in ``r v_c`` for the
    nonlinear model -- see Fossen 2021, Property 10.1).

    Parameters
    ----------
    u, v : float
        Surge and sway velocity over ground, m/s.
    psi : float
        Heading, rad.
    v_cN, v_cE : float
        Current velocity in NED, m/s.

    Returns
    -------
    (u_r, v_r) : tuple of float
        Relative surge and sway velocity, m/s (the yaw rate is unchanged).
    """
    c = math.cos(psi)
    s = math.sin(psi)
    return (u - (c * v_cN + s * v_cE), v - (-s * v_cN + c * v_cE))


def current_load(hydro, u, v, r, psi, v_cN, v_cE, base=None):
    """The load of the current on the vessel, body frame (N, N, N m): ``D(nu) nu - D(nu_r) nu_r``.

    The vessel model subtracts the damping of the velocity over ground, ``D(nu) nu``; with a
    current the damping acts on the velocity relative to the water, ``nu_r = nu - R^T v_c``
    (:func:`relative_velocity`; Fossen 2021, section 10.3; the rotation of ``v_c`` in the body
    frame at low yaw rate is neglected): the difference is a load. The plant applies it
    (docking/plant.py) and the controller's estimate evaluates it on the measured velocity
    (``docking.closed_loop.current_load_estimate``).

    Parameters
    ----------
    hydro : callable
        ``hydro(u, v, r) -> (X, Y, N)``, the vessel's ``D(nu) nu`` (``VesselDynamics.hydro``).
    u, v, r : float
        Body velocity over ground, m/s, m/s, rad/s.
    psi : float
        Heading, rad.
    v_cN, v_cE : float
        Current velocity in NED, m/s.
    base : 3 floats or None
        A load to add this one to: ``base + D(nu) nu - D(nu_r) nu_r`` per component, summed in
        that order (the plant's thrust and wind load); None: the current's load alone.
    """
    ur, vr = relative_velocity(u, v, psi, v_cN, v_cE)
    h0 = hydro(u, v, r)
    h1 = hydro(ur, vr, r)
    if base is None:
        return (h0[0] - h1[0], h0[1] - h1[1], h0[2] - h1[2])
    return (base[0] + h0[0] - h1[0], base[1] + h0[1] - h1[1], base[2] + h0[2] - h1[2])


# --------------------------------------------------------------------------- weather at the quay
#: Wind-speed factor in the near wake of a solid quay structure (assumed, because windbreak
#: practice reports about a quarter of the free wind within ~5 heights behind a solid break).
SHELTER_MIN = 0.25
#: Coefficient C of the far-wake deficit ``C H / x`` (x downstream distance, H height): the form
#: of Counihan, Hunt & Jackson (1974), J. Fluid Mech. 64:529-563, whose velocity deficit behind a
#: two-dimensional surface obstacle decays as (x / H)^-1; C = 5 (assumed, because it gives half
#: the free wind 10 H downstream, as windbreak practice reports).
SHELTER_DECAY = 5.0


def shelter_factor(N, E, beta_w, walls, height):
    """Wind-speed factor in [SHELTER_MIN, 1] of a quay structure of ``height`` on a point downwind.

    For each wall (a :class:`docking.quay.Wall`, quay side along its normal ``n``), a wind
    blowing out of the quay (``cos theta = -(cos beta_w, sin beta_w) . n > 0``) reaches the
    point ``(N, E)`` after ``x = d / cos theta`` over water, ``d`` the point's distance from the
    wall line; if that upwind ray leaves the wall within its ``extent``, the speed is reduced by
    the deficit ``min(1 - SHELTER_MIN, SHELTER_DECAY H / x)``. Wind from the sea (``cos theta
    <= 0``) or past the wall's ends is not sheltered. The smallest factor of the walls applies.

    Parameters
    ----------
    N, E : float
        Position [m] (NED).
    beta_w : float
        Direction the wind blows to [rad].
    walls : sequence of docking.quay.Wall
    height : float
        Height H [m] of the quay structure above the water (``wind.shelter_height``); 0: none.

    Returns
    -------
    float
    """
    if height <= 0.0:
        return 1.0
    dN, dE = math.cos(beta_w), math.sin(beta_w)
    best = 1.0
    for w in walls:
        cb, sb = math.cos(w.beta), math.sin(w.beta)
        cos_t = -(dN * cb + dE * sb)
        if cos_t <= 1e-12:
            continue
        d = -((N - w.point[0]) * cb + (E - w.point[1]) * sb)
        d = max(d, 0.0)
        x = d / cos_t
        s_up = w.along(N - x * dN, E - x * dE)
        if not w.extent[0] <= s_up <= w.extent[1]:
            continue
        deficit = 1.0 - SHELTER_MIN if x <= 0.0 else min(1.0 - SHELTER_MIN, SHELTER_DECAY * height / x)
        best = min(best, 1.0 - deficit)
    return best


def quay_current(N, E, current, walls, decay):
    """The current at ``(N, E)`` turned along the walls near it (NED, m/s).

    An impermeable wall admits no flow through it; within a few ``decay`` lengths of each wall
    (within its extent) the component of the free current ``current`` into the wall is scaled by
    ``1 - exp(-d / decay)``, ``d >= 0`` the distance from the wall line, so that at the wall the
    current runs along it with the free current's tangential component (a simple profile; its
    exponential form and ``decay`` are assumed). ``decay`` None: the uniform current.
    """
    vN, vE = current
    if decay is None or (vN == 0.0 and vE == 0.0):
        return (vN, vE)
    for w in walls:
        if not w.extent[0] <= w.along(N, E) <= w.extent[1]:
            continue
        cb, sb = math.cos(w.beta), math.sin(w.beta)
        d = max(-((N - w.point[0]) * cb + (E - w.point[1]) * sb), 0.0)
        k = math.exp(-d / decay) * (vN * cb + vE * sb)
        vN, vE = vN - k * cb, vE - k * sb
    return (vN, vE)


# --------------------------------------------------------------------------- figure
def plot_wind_loads(*args, **kwargs):
    """Moved to :func:`docking.plots.plot_wind_loads` (kept here for earlier callers)."""
    from .plots import plot_wind_loads as _plot
    return _plot(*args, **kwargs)
