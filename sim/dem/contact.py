"""Contact laws of the DEM engine (paper Sec. 2.2.1, Eqs. 12-18).

Normal force (Eq. 12, Hertz spring + Tsuji dashpot, no tension):

.. math::

    F_n = \\max\\bigl(0,\\; k_n \\delta^{3/2} + \\eta\\, v_n\\bigr),\\qquad
    \\eta = \\alpha \\sqrt{m^* k_n}\\, \\delta^{1/4}        \\quad (16)

with ``v_n`` the approach speed (> 0 while closing).  ``k_n`` is Table 2's
stiffness, ``c_pp sqrt(r_i r_j / (r_i + r_j))`` between particles (Eq. 14's
radius dependence; ``c_pp = 2.5e9 N/m^2``) and ``c_pw sqrt(r_i)`` against a wall
(Eq. 15; ``c_pw = 4.5e9 N/m^2``).

**Which mass enters eta.**  The paper's Eq. 16 writes ``m_i``.  We use the
reduced mass ``m* = m_i m_j / (m_i + m_j)`` for particle-particle contacts and
``m* = m_i`` against a wall (an infinitely heavy partner).  The relative
coordinate of a head-on collision obeys ``m* delta'' = -F_n`` exactly, and with
``eta = alpha sqrt(m* k) delta^(1/4)`` that equation becomes one dimensionless
ODE whose only parameter is ``alpha`` (see :func:`restitution_from_alpha`):
the coefficient of restitution then depends on ``alpha`` alone, not on the
impact speed, the stiffness or the mass ratio, and one ``alpha`` gives the
same ``e`` between particles and against the walls.  With ``m_i`` instead,
equal spheres would have an effective ``alpha`` larger by ``sqrt 2`` than
against a wall (e = 0.85 instead of 0.89 at Table 2's value).

**No tension.**  The total normal force is clipped at zero; late in the
rebound the dashpot would otherwise pull the surfaces together.  The
``alpha(e)`` inversion integrates the same clipped law, so the kernel's
restitution equals the input (tested by a numerical collision).

Tangential force, model ``"coulomb"`` (Eq. 17 on Eq. 18's contact-point slip
velocity ``v_t``, including rotation):

.. math::

    \\mathbf F_t = -\\min\\Bigl(\\mu F_n,\\; \\beta\\, m_t \\frac{|v_t|}{\\Delta t}\\Bigr)
                  \\frac{\\mathbf v_t}{|\\mathbf v_t|},\\qquad
    \\frac{1}{m_t} = \\sum_{\\text{bodies}} \\Bigl(\\frac1m + \\frac{r^2}{I}\\Bigr)

**Regularisation near zero slip.**  Coulomb's law is discontinuous at
``v_t = 0``.  The cap ``beta m_t |v_t| / dt`` is a fraction ``beta``
(``stick_fraction``) of the force that would stop the contact point's slip
within one time step; below ``|v_t| = mu F_n dt / (beta m_t)`` the law is a
viscous one that drives the slip to zero geometrically (factor ``1 - beta``
per step), i.e. sticking, with a creep speed of order ``F dt / (beta m_t)``
(about 5e-5 m/s for a sphere rolling down a 30 degree slope at dt = 1 us).
The force is always antiparallel to the slip it is evaluated with, so
``F_t . v_t <= 0``: friction never injects energy.

Tangential force, model ``"mindlin"`` (tangential spring with history):
the elastic tangential displacement ``xi`` (kept in the tangent plane,
rotated with the contact) gives ``F_t = -k_t xi - eta_t v_t``, capped at
``mu F_n`` (then ``xi`` is reset to the value that carries the capped force),
with Mindlin's no-slip stiffness ``k_t = kappa 1.5 k_n delta^(1/2)``, ``kappa =
2(1 - nu)/(2 - nu)`` (the ratio of Mindlin's to Hertz's tangent stiffness for
like materials) and ``eta_t = alpha sqrt(m_t k_t / 1.5)`` (the normal
dashpot's damping ratio).  Because ``k_t`` grows with the overlap, a fixed
``xi`` would gain energy as the contact is loaded; ``xi`` is scaled by
``sqrt(k_old/k_t)`` then, so that stiffening stores no energy it was not given
(softening releases it, booked as friction dissipation).  Its elastic energy ``|F_t + eta_t v_t|^2 / (2 k_t)``
is held in the contact; what a contact still holds when it slips or separates
is booked as friction dissipation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

from numba import njit
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import beta

from tmpd.sim.errors import InputError

#: friction models by name -> kernel code
FRICTION_MODELS: dict[str, int] = {"coulomb": 0, "mindlin": 1}


# ----------------------------------------------------------------------------
# alpha from e: the dimensionless contact ODE
# ----------------------------------------------------------------------------
def _collide_dimensionless(alpha: float, damping: bool = True) -> tuple[float, float]:
    """Integrate ``x'' = -max(0, x^(3/2) + alpha x^(1/4) x')``, ``x(0)=0, x'(0)=1``.

    Scaling ``delta = L x``, ``t = T tau`` with ``L^(5/4) = v0 sqrt(m*/k)``,
    ``T = L / v0`` turns Eqs. 12 and 16 for a head-on collision into this ODE
    with ``alpha`` as its only parameter.  Returns (restitution, dimensionless
    contact time), ending at ``x = 0`` or, if the force vanishes earlier, at
    the rebound speed reached then (the surfaces separate at constant speed).
    """

    a = alpha if damping else 0.0

    def rhs(_t, y):
        x, v = y
        xp = x if x > 0.0 else 0.0
        f = xp * math.sqrt(xp) + a * math.sqrt(math.sqrt(xp)) * v
        return (v, -(f if f > 0.0 else 0.0))

    def back_at_zero(_t, y):
        return y[0]

    back_at_zero.terminal = True
    back_at_zero.direction = -1
    sol = solve_ivp(rhs, (0.0, 100.0), (0.0, 1.0), events=back_at_zero, method="DOP853",
                    rtol=1e-11, atol=1e-14, first_step=1e-6, max_step=0.02)
    if not sol.t_events[0].size:  # pragma: no cover - alpha far outside any use
        raise InputError(f"alpha = {alpha!r}: the dimensionless collision did not end; valid: 0 <= alpha < 5")
    return float(-sol.y_events[0][0][1]), float(sol.t_events[0][0])


@lru_cache(maxsize=64)
def restitution_from_alpha(alpha: float) -> float:
    """Coefficient of restitution ``e`` (1) of the Hertz-Tsuji law for ``alpha`` (1).

    Independent of impact speed, stiffness and masses (reduced mass in Eq. 16).
    """
    if not (0.0 <= alpha < 5.0):
        raise InputError(f"alpha = {alpha!r}; valid: 0 <= alpha < 5")
    if alpha == 0.0:
        return 1.0
    return _collide_dimensionless(alpha)[0]


@lru_cache(maxsize=64)
def tsuji_alpha(restitution: float) -> float:
    """Tsuji's damping coefficient ``alpha`` (1, Eq. 16) for a restitution ``e`` (1).

    Inverts :func:`restitution_from_alpha` by Brent's method on ``[0, 4]``
    (``e`` from 1 down to about 0.12); ``e = 1`` gives ``alpha = 0``.
    """

    e = float(restitution)
    lo_e = restitution_from_alpha(4.0)
    if not (lo_e < e <= 1.0):
        raise InputError(f"restitution = {restitution!r}; valid: {lo_e:.3f} < e <= 1 (Hertz-Tsuji law, no tension)")
    if e == 1.0:
        return 0.0
    return float(brentq(lambda a: restitution_from_alpha(a) - e, 0.0, 4.0, xtol=1e-13, rtol=1e-13))


#: dimensionless Hertz contact time: t_c = HERTZ_TAU * (m*/k)^(2/5) v^(-1/5)
#: = 2 (5/4)^(2/5) * (2/5) B(2/5, 1/2)
def _hertz_tau() -> float:
    return 2.0 * 1.25 ** 0.4 * 0.4 * float(beta(0.4, 0.5))


HERTZ_TAU = _hertz_tau()


def hertz_contact_time(m_eff: float, k_n: float, speed: float) -> float:
    """Closed-form duration (s) of an undamped Hertz impact.

    :math:`t_c = 2 (5/4)^{2/5} \\tfrac25 B(\\tfrac25,\\tfrac12)\\,(m^*/k_n)^{2/5} v^{-1/5}`
    for effective mass ``m_eff`` (kg), stiffness ``k_n`` (N/m^1.5) and impact
    speed ``speed`` (m/s).
    """
    return HERTZ_TAU * (m_eff / k_n) ** 0.4 * speed ** -0.2


def hertz_max_overlap(m_eff: float, k_n: float, speed: float) -> float:
    """Largest overlap (m) of an undamped Hertz impact: ``(5 m* v^2 / (4 k_n))^(2/5)``."""
    return (1.25 * m_eff * speed * speed / k_n) ** 0.4


def hertz_overlap_speed(m_eff: float, k_n: float, overlap: float) -> float:
    """Impact speed (m/s) of an undamped Hertz impact whose largest overlap is ``overlap`` (m): the
    inverse of :func:`hertz_max_overlap`, ``sqrt(4 k_n overlap^(5/2) / (5 m*))``."""
    return math.sqrt(0.8 * k_n * overlap ** 2.5 / m_eff)


def mindlin_ratio(poisson_ratio: float) -> float:
    """Mindlin's tangential over Hertz's normal tangent stiffness, ``2(1-nu)/(2-nu)`` (1)."""
    return 2.0 * (1.0 - poisson_ratio) / (2.0 - poisson_ratio)


@dataclass(frozen=True)
class ContactLaw:
    """Contact law parameters (Table 2), validated once.

    Parameters
    ----------
    kn_pp_coeff : float
        Particle-particle Hertz coefficient ``c_pp`` (N/m^2): ``k_n = c_pp sqrt(r_i r_j/(r_i+r_j))`` (N/m^1.5).
    kn_pw_coeff : float
        Particle-wall Hertz coefficient ``c_pw`` (N/m^2): ``k_n = c_pw sqrt(r_i)`` (N/m^1.5).
    restitution : float
        Coefficient of restitution ``e`` (1), the same for every partner.
    friction : float
        Coulomb coefficient ``mu`` (1), the same for every partner.
    poisson_ratio : float
        Particle Poisson ratio (1); only the Mindlin model uses it.
    friction_model : str
        ``"coulomb"`` (Eq. 17, regularised) or ``"mindlin"`` (tangential spring with history).
    """

    kn_pp_coeff: float
    kn_pw_coeff: float
    restitution: float
    friction: float
    poisson_ratio: float
    friction_model: str = "coulomb"

    def __post_init__(self):
        for name in ("kn_pp_coeff", "kn_pw_coeff"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 < v < math.inf):
                raise InputError(f"ContactLaw.{name} = {v!r}; valid: a finite number > 0 N/m^2")
        if not (0.0 < self.restitution <= 1.0):
            raise InputError(f"ContactLaw.restitution = {self.restitution!r}; valid: 0 < e <= 1")
        if not (0.0 <= self.friction < 10.0):
            raise InputError(f"ContactLaw.friction = {self.friction!r}; valid: 0 <= mu < 10")
        if not (0.0 <= self.poisson_ratio < 0.5):
            raise InputError(f"ContactLaw.poisson_ratio = {self.poisson_ratio!r}; valid: 0 <= nu < 0.5")
        if self.friction_model not in FRICTION_MODELS:
            raise InputError(f"ContactLaw.friction_model = {self.friction_model!r}; valid: "
                             + " or ".join(repr(k) for k in FRICTION_MODELS))
        tsuji_alpha(self.restitution)  # validates the range

    @property
    def alpha(self) -> float:
        """Tsuji's alpha (1) for :attr:`restitution`."""
        return tsuji_alpha(self.restitution)

    @property
    def kt_ratio(self) -> float:
        """Mindlin stiffness ratio ``2(1-nu)/(2-nu)`` (1)."""
        return mindlin_ratio(self.poisson_ratio)

    def k_pp(self, r_i: float, r_j: float) -> float:
        """Particle-particle stiffness (N/m^1.5) for radii ``r_i``, ``r_j`` (m)."""
        return self.kn_pp_coeff * math.sqrt(r_i * r_j / (r_i + r_j))

    def k_pw(self, r_i: float) -> float:
        """Particle-wall stiffness (N/m^1.5) for radius ``r_i`` (m)."""
        return self.kn_pw_coeff * math.sqrt(r_i)

    @classmethod
    def from_inputs(cls, inputs, friction_model: str = "coulomb") -> "ContactLaw":
        """Read ``particles.{kn_pp_coeff, kn_pw_coeff, restitution, friction, poisson_ratio}``."""
        return cls(kn_pp_coeff=float(inputs["particles.kn_pp_coeff"]),
                   kn_pw_coeff=float(inputs["particles.kn_pw_coeff"]),
                   restitution=float(inputs["particles.restitution"]),
                   friction=float(inputs["particles.friction"]),
                   poisson_ratio=float(inputs["particles.poisson_ratio"]),
                   friction_model=friction_model)


# ----------------------------------------------------------------------------
# compiled force law (used by the kernel for particle and wall contacts alike)
# ----------------------------------------------------------------------------
@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def contact_force(nx, ny, nz, delta, vx, vy, vz, k, c, mt, mu, kt_ratio, alpha, stick, dt,
                  model, hist, h):
    """Force on body i of one contact (Eqs. 12, 16, 17 with Eq. 18's slip).

    Parameters
    ----------
    nx, ny, nz : float
        Unit normal from i's centre towards the partner (1).
    delta : float
        Overlap (m), > 0.
    vx, vy, vz : float
        Velocity of i's contact point relative to the partner's (m/s), Eq. 18.
    k : float
        Hertz stiffness (N/m^1.5).
    c : float
        Tsuji dashpot ``alpha sqrt(m* k)`` (N s/m^(5/4)); ``eta = c delta^(1/4)``.
    mt : float
        Effective mass of the contact point's tangential motion (kg).
    mu : float
        Friction coefficient (1).
    kt_ratio, alpha : float
        Mindlin ratio and Tsuji alpha (1), Mindlin model only.
    stick : float
        Coulomb regularisation fraction ``beta`` (1).
    dt : float
        Time step (s).
    model : int
        0 Coulomb, 1 Mindlin.
    hist : ndarray (m, 4)
        Tangential spring displacement (m, 3 columns) and the stiffness it was
        last used with (N/m), Mindlin only; row ``h`` is read and updated.

    Returns
    -------
    fs, fd : float
        Spring and dashpot parts of the normal force (N); the force on i is
        ``-(fs + fd) n``; ``fs + fd >= 0``.
    ftx, fty, ftz : float
        Tangential force on i (N).
    ut : float
        Elastic energy held in the tangential spring (J); 0 for Coulomb.
    """
    if model == 0:
        fs, fd, ftx, fty, ftz = coulomb_contact(nx, ny, nz, delta, vx, vy, vz, k, c, mt, mu, stick / dt)
        return fs, fd, ftx, fty, ftz, 0.0
    sd = math.sqrt(delta)
    fs = k * delta * sd
    vn = vx * nx + vy * ny + vz * nz
    fn = max(fs + c * math.sqrt(sd) * vn, 0.0)  # no tension
    fd = fn - fs
    tx = vx - vn * nx
    ty = vy - vn * ny
    tz = vz - vn * nz
    # rotate the stored displacement into the current tangent plane, keep its length
    hx = hist[h, 0]
    hy = hist[h, 1]
    hz = hist[h, 2]
    old2 = hx * hx + hy * hy + hz * hz
    if old2 > 0.0:
        hn = hx * nx + hy * ny + hz * nz
        hx -= hn * nx
        hy -= hn * ny
        hz -= hn * nz
        new2 = hx * hx + hy * hy + hz * hz
        if new2 > 0.0:
            s = math.sqrt(old2 / new2)
            hx *= s
            hy *= s
            hz *= s
    kt = kt_ratio * 1.5 * k * sd
    # a stiffening contact must not create energy: keep 1/2 k_t |xi|^2 (softening releases it)
    kold = hist[h, 3]
    if kold > 0.0 and kt > kold:
        s = math.sqrt(kold / kt)
        hx *= s
        hy *= s
        hz *= s
    hx += tx * dt
    hy += ty * dt
    hz += tz * dt
    et = alpha * math.sqrt(mt * kt / 1.5)
    ftx = -kt * hx - et * tx
    fty = -kt * hy - et * ty
    ftz = -kt * hz - et * tz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    fmax = mu * fn
    if ft2 > fmax * fmax:
        s = fmax / math.sqrt(ft2)
        ftx *= s
        fty *= s
        ftz *= s
        # spring displacement that carries the capped force (dashpot part removed)
        hx = -(ftx + et * tx) / kt
        hy = -(fty + et * ty) / kt
        hz = -(ftz + et * tz) / kt
    hist[h, 0] = hx
    hist[h, 1] = hy
    hist[h, 2] = hz
    hist[h, 3] = kt
    ut = 0.5 * kt * (hx * hx + hy * hy + hz * hz)
    return fs, fd, ftx, fty, ftz, ut


@njit(cache=True, inline="always", fastmath={"contract", "arcp", "nsz"}, error_model="numpy")
def coulomb_contact(nx, ny, nz, delta, vx, vy, vz, k, c, mt, mu, stick_over_dt):
    """Hertz-Tsuji normal force and regularised Coulomb friction, branch-free (vectorisable).

    Same arguments as :func:`contact_force` (``stick_over_dt = beta / dt``, 1/s);
    returns ``fs, fd, ftx, fty, ftz`` (N).  With no slip the friction is zero:
    ``min(mu F_n / |v_t|, beta m_t / dt) v_t`` with ``|v_t|`` floored at 1e-300 m/s.
    """
    sd = math.sqrt(delta)
    fs = k * delta * sd
    vn = vx * nx + vy * ny + vz * nz
    fn = max(fs + c * math.sqrt(sd) * vn, 0.0)  # no tension (branch-free: the clip is unpredictable)
    fd = fn - fs
    tx = vx - vn * nx
    ty = vy - vn * ny
    tz = vz - vn * nz
    vt = math.sqrt(tx * tx + ty * ty + tz * tz) + 1e-300
    f = min(mu * fn / vt, stick_over_dt * mt)
    return fs, fd, -f * tx, -f * ty, -f * tz
