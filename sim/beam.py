r"""Exact modal analysis of a segmented Euler–Bernoulli cantilever with rigid bodies at its nodes.

The structure (paper Sec. 2.1.1, Eqs. 1–6) is a chain of uniform segments
clamped at ``x = 0`` (rigidly, or through a rotational spring), with a rigid
body at the end of every segment: the tip block at ``x = L1`` and the particle
enclosure at ``x = L1 + L2``.  On segment ``n`` (local coordinate
:math:`\xi \in [0, L_n]`) a mode is

.. math::  \phi(\xi) = c_1\cos\beta\xi + c_2\sin\beta\xi + c_3 e^{-\beta\xi} + c_4 e^{-\beta(L_n-\xi)},
           \qquad \beta_n^4 = \omega^2 \rho_n A_n / (E_n I_n)

which spans the same functions as Eq. 2's cosh/sinh but stays bounded for any
:math:`\beta L`, so the boundary-condition matrix is well scaled.  A rigid body
attached at a node with displacement ``w`` and slope ``θ`` has the mass matrix
``[[m, S], [S, J]]`` with first moment ``S = m e`` (``e``: axial offset of its
centre of mass from the node) and ``J = J_c + m e²`` about the node; with
``e = 0`` the node conditions are Eqs. 5c–5d and 5g–5h.

Root search
-----------
The Wittrick–Williams algorithm counts exactly how many natural frequencies lie
below a trial ``ω``: ``J(ω) = Σ_segments J0 + s{K(ω)}``, with ``J0`` the
clamped–clamped frequencies of each segment below ``ω`` and ``s{K}`` the
number of negative eigenvalues of the assembled dynamic stiffness matrix.
Bisection on this count isolates every root in a bracket holding exactly one,
so none is skipped or counted twice; each is then refined by Brent's method on
the sign change of the row-scaled determinant of the boundary-condition matrix.

Mode shapes are mass-normalised including the bodies:
``∫ ρA φ_r φ_s dx + Σ_b [φ, φ']_r M_b [φ, φ']_s = δ_rs``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from tmpd.sim.errors import InputError, require_positive


_KRYLOV_TERMS = 24
_FACT = np.array([float(math.factorial(k)) for k in range(4 * _KRYLOV_TERMS + 4)])
#: βL up to which a segment uses the Krylov basis (its series converges fast there)
KRYLOV_MAX_LAMBDA = 6.0


@dataclass(frozen=True)
class Segment:
    """A uniform beam segment.

    Parameters
    ----------
    length : float  Segment length (m).
    EI : float  Bending stiffness E·I (N·m²).
    rhoA : float  Mass per unit length ρ·A (kg/m).
    """

    length: float
    EI: float
    rhoA: float

    def __post_init__(self):
        require_positive("segment length", self.length, "m")
        require_positive("segment EI", self.EI, "N*m^2")
        require_positive("segment rhoA", self.rhoA, "kg/m")

    @classmethod
    def rectangular(cls, length: float, width: float, thickness: float, youngs_modulus: float,
                    density: float, name: str = "beam") -> "Segment":
        """Segment of rectangular section: lengths (m), modulus (Pa), density (kg/m³)."""
        for f, v, u in (("length", length, "m"), ("width", width, "m"), ("thickness", thickness, "m"),
                        ("youngs_modulus", youngs_modulus, "Pa"), ("density", density, "kg/m^3")):
            require_positive(f"{name}.{f}", v, u)
        area = width * thickness
        return cls(length, youngs_modulus * width * thickness**3 / 12.0, density * area)

    @property
    def mass(self) -> float:
        """Segment mass (kg)."""
        return self.rhoA * self.length

    def beta(self, omega: float) -> float:
        """Wavenumber β (1/m) at circular frequency ``omega`` (rad/s), Eq. 3."""
        return math.sqrt(omega) * (self.rhoA / self.EI) ** 0.25

    def basis(self, xi: np.ndarray, beta: float, n: int, kind: str = "exp") -> np.ndarray:
        """n-th derivative of the four basis functions at local ``xi`` (m); shape (len(xi), 4).

        ``kind="exp"``: cos βξ, sin βξ, e^{−βξ}, e^{−β(L−ξ)}, bounded for any βL.
        ``kind="krylov"``: the Krylov–Duncan functions S, T/λ, U/λ², V/λ³ of βξ (λ = βL), which tend
        to 1, ξ/L, (ξ/L)²/2, (ξ/L)³/6 and stay well conditioned on a segment short against the
        wavelength; summed as their (all-positive) power series, meant for λ ≤ 6.
        """
        xi = np.atleast_1d(np.asarray(xi, dtype=float))
        bx = beta * xi
        out = np.empty((xi.size, 4))
        if kind == "krylov":
            lam = beta * self.length
            k4 = np.arange(_KRYLOV_TERMS)[:, None] * 4
            for j in range(4):
                i = (j - n) % 4  # d/dx cycles S -> V -> U -> T -> S, each with a factor β
                p = k4 + i
                out[:, j] = beta**n * np.sum(bx[None, :] ** p / _FACT[p], axis=0) / lam**j
            return out
        ph = n * math.pi / 2
        out[:, 0] = beta**n * np.cos(bx + ph)
        out[:, 1] = beta**n * np.sin(bx + ph)
        out[:, 2] = (-beta) ** n * np.exp(-bx)
        out[:, 3] = beta**n * np.exp(-beta * (self.length - xi))
        return out

    def end_matrices(self, beta: float, kind: str = "exp") -> tuple[np.ndarray, np.ndarray]:
        """(A, F): end displacements ``[w0, θ0, wL, θL] = A c`` and nodal forces
        ``[f0, m0, fL, mL] = F c`` with ``f0 = EI w'''(0)``, ``m0 = -EI w''(0)``,
        ``fL = -EI w'''(L)``, ``mL = EI w''(L)`` (forces the nodes apply to the segment)."""
        ends = np.array([0.0, self.length])
        b = [self.basis(ends, beta, n, kind) for n in range(4)]
        A = np.array([b[0][0], b[1][0], b[0][1], b[1][1]])
        F = self.EI * np.array([b[3][0], -b[2][0], -b[3][1], b[2][1]])
        return A, F


@dataclass(frozen=True)
class RigidBody:
    """A rigid body attached to a beam node.

    Parameters
    ----------
    mass : float  Mass m (kg).
    first_moment : float  S = m·e (kg·m), ``e`` the axial offset of its centre of mass from the node.
    inertia : float  Pitch inertia J about the node (kg·m²), ``J = J_c + m e²``.
    name : str  Label for reports.
    """

    mass: float = 0.0
    first_moment: float = 0.0
    inertia: float = 0.0
    name: str = ""

    def __post_init__(self):
        if not (self.mass >= 0 and math.isfinite(self.mass)):
            raise InputError(f"{self.name or 'body'}.mass = {self.mass!r} kg; valid: a finite number >= 0 kg")
        if not (self.inertia >= 0 and math.isfinite(self.inertia)):
            raise InputError(f"{self.name or 'body'}.inertia = {self.inertia!r} kg*m^2; valid: >= 0 kg*m^2")
        if self.first_moment**2 > self.mass * self.inertia * (1 + 1e-12) + 1e-300:
            raise InputError(f"{self.name or 'body'}: first moment {self.first_moment:g} kg*m exceeds "
                             f"sqrt(m J) = {math.sqrt(self.mass * self.inertia):g}; the mass matrix would not be positive")

    @classmethod
    def from_com(cls, mass: float, com_offset: float = 0.0, inertia_com: float = 0.0, name: str = "") -> "RigidBody":
        """Body from its mass (kg), centre-of-mass offset from the node (m) and inertia about its centre (kg·m²)."""
        return cls(mass, mass * com_offset, inertia_com + mass * com_offset**2, name)

    def __add__(self, other: "RigidBody") -> "RigidBody":
        """Two bodies rigidly joined at the same node."""
        name = "+".join(n for n in (self.name, other.name) if n)
        return RigidBody(self.mass + other.mass, self.first_moment + other.first_moment,
                         self.inertia + other.inertia, name)

    @property
    def matrix(self) -> np.ndarray:
        """2×2 mass matrix on (w, θ) of the node: [[m, S], [S, J]]."""
        return np.array([[self.mass, self.first_moment], [self.first_moment, self.inertia]])


@dataclass(frozen=True)
class SegmentedBeam:
    """Cantilever of uniform segments; ``bodies[k]`` sits at the end of ``segments[k]``.

    Parameters
    ----------
    segments : tuple of Segment  From the clamp outwards.
    bodies : tuple of RigidBody  One per segment end (use ``RigidBody()`` for none).
    clamp_stiffness : float  Rotational stiffness of the clamp (N·m/rad); ``inf`` is rigid (Eq. 5b).
    links : tuple of float  Length (m) of a rigid, massless link between the body at the end of
        segment k and the start of segment k+1 (one per interior node; default all 0, Eqs. 5e–5f).
        Across a link ``w⁺ = w⁻ + a θ⁻`` and ``θ⁺ = θ⁻``.
    """

    segments: tuple[Segment, ...]
    bodies: tuple[RigidBody, ...]
    clamp_stiffness: float = math.inf
    labels: tuple[str, ...] = field(default=(), compare=False)
    links: tuple[float, ...] = ()

    def __post_init__(self):
        if len(self.segments) < 1:
            raise InputError("segments: none given; valid: one or more segments")
        if len(self.bodies) != len(self.segments):
            raise InputError(f"bodies: {len(self.bodies)} given for {len(self.segments)} segments; "
                             "valid: one body per segment end")
        if not self.clamp_stiffness > 0:
            raise InputError(f"clamp_stiffness = {self.clamp_stiffness!r} N*m/rad; valid: > 0 (inf for rigid)")
        if not self.links:
            object.__setattr__(self, "links", (0.0,) * (len(self.segments) - 1))
        if len(self.links) != len(self.segments) - 1 or any(not (a >= 0 and math.isfinite(a)) for a in self.links):
            raise InputError(f"links = {self.links!r}; valid: {len(self.segments) - 1} finite lengths >= 0 m")

    @property
    def segment_start(self) -> np.ndarray:
        """x where each segment starts (m)."""
        starts, x = [], 0.0
        for k, s in enumerate(self.segments):
            starts.append(x)
            x += s.length + (self.links[k] if k < len(self.links) else 0.0)
        return np.array(starts)

    @property
    def node_x(self) -> np.ndarray:
        """x of the clamp and of every body node (segment ends) (m)."""
        return np.concatenate([[0.0], self.segment_start + [s.length for s in self.segments]])

    def link_matrix(self, k: int) -> np.ndarray:
        """T with (w, θ) at the start of segment k+1 = T (w, θ) at the end of segment k."""
        return np.array([[1.0, self.links[k]], [0.0, 1.0]])

    @property
    def total_mass(self) -> float:
        """Mass of beam segments and bodies (kg)."""
        return sum(s.mass for s in self.segments) + sum(b.mass for b in self.bodies)

    # -- boundary-condition matrix (well scaled) -------------------------------------------------
    def basis_kinds(self, omega: float) -> tuple[str, ...]:
        """Basis per segment for a search up to ``omega``: Krylov where βL ≤ 6 there, else exponential."""
        return tuple("krylov" if s.beta(omega) * s.length <= KRYLOV_MAX_LAMBDA else "exp" for s in self.segments)

    def bc_matrix(self, omega: float, kinds: tuple[str, ...] | None = None) -> np.ndarray:
        """The 4n×4n boundary/compatibility matrix at ``omega`` (rad/s), rows scaled to unit max-norm."""
        n = len(self.segments)
        rows = []
        kinds = kinds or self.basis_kinds(omega)
        ends = [s.end_matrices(s.beta(omega), kd) for s, kd in zip(self.segments, kinds)]

        def place(k, r):
            row = np.zeros(4 * n)
            row[4 * k:4 * k + 4] = r
            return row

        A0, F0 = ends[0]
        rows.append(place(0, A0[0]))  # w(0) = 0
        if math.isinf(self.clamp_stiffness):
            rows.append(place(0, A0[1]))  # θ(0) = 0
        else:  # m0 + k θ0 = 0
            rows.append(place(0, F0[1] + self.clamp_stiffness * A0[1]))
        for k in range(n):
            A, F = ends[k]
            Mb = -omega**2 * self.bodies[k].matrix
            dyn = F[2:4] + Mb @ A[2:4]  # (2, 4): end forces + body inertia on segment k's end
            if k + 1 < n:
                An, Fn = ends[k + 1]
                T = self.link_matrix(k)
                TA = T @ A[2:4]
                TF = T.T @ Fn[0:2]  # the next segment's end forces, carried back across the link
                for i in range(2):  # compatibility of w and θ
                    rows.append(place(k, TA[i]) - place(k + 1, An[i]))
                for i in range(2):  # equilibrium of the node
                    rows.append(place(k, dyn[i]) + place(k + 1, TF[i]))
            else:
                for i in range(2):
                    rows.append(place(k, dyn[i]))
        M = np.array(rows)
        return M / np.abs(M).max(axis=1, keepdims=True)

    def scaled_determinant(self, omega: float, kinds: tuple[str, ...] | None = None) -> float:
        """Determinant of :meth:`bc_matrix` (dimensionless, continuous in ω for fixed ``kinds``, no poles)."""
        return float(np.linalg.det(self.bc_matrix(omega, kinds)))

    # -- Wittrick–Williams count ---------------------------------------------------------------
    def dynamic_stiffness(self, omega: float, kinds: tuple[str, ...] | None = None) -> np.ndarray:
        """Assembled dynamic stiffness on the node DOFs (w, θ of nodes 1..n; θ0 first if the clamp is elastic)."""
        n = len(self.segments)
        elastic = not math.isinf(self.clamp_stiffness)
        off = 1 if elastic else 0
        K = np.zeros((off + 2 * n, off + 2 * n))
        kinds = kinds or self.basis_kinds(omega)
        for k, s in enumerate(self.segments):
            A, F = s.end_matrices(s.beta(omega), kinds[k])
            Ke = np.linalg.solve(A.T, F.T).T  # F A^-1
            Ke = 0.5 * (Ke + Ke.T)
            if k > 0:  # the left end sits across the rigid link from node k
                G = np.eye(4)
                G[0:2, 0:2] = self.link_matrix(k - 1)
                Ke = G.T @ Ke @ G
            if k == 0:
                left = [None, 0 if elastic else None]  # w0 = 0; θ0 free only on an elastic clamp
            else:
                left = [off + 2 * k - 2, off + 2 * k - 1]
            dofs = left + [off + 2 * k, off + 2 * k + 1]
            for a, da in enumerate(dofs):
                if da is None:
                    continue
                for b, db in enumerate(dofs):
                    if db is not None:
                        K[da, db] += Ke[a, b]
            K[off + 2 * k:off + 2 * k + 2, off + 2 * k:off + 2 * k + 2] -= omega**2 * self.bodies[k].matrix
        if elastic:
            K[0, 0] += self.clamp_stiffness
        return K

    def count_below(self, omega: float, kinds: tuple[str, ...] | None = None) -> int:
        """Number of natural frequencies below ``omega`` (rad/s), by Wittrick–Williams."""
        if omega <= 0:
            return 0
        j0 = sum(_clamped_clamped_count(s.beta(omega) * s.length) for s in self.segments)
        K = self.dynamic_stiffness(omega, kinds)
        # scale to unit diagonal magnitude (a congruence: preserves the inertia of K)
        d = 1.0 / np.sqrt(np.maximum(np.abs(np.diag(K)), 1e-300))
        return j0 + int(np.sum(np.linalg.eigvalsh(K * d[:, None] * d[None, :]) < 0))

    # -- modes ---------------------------------------------------------------------------------
    def modes(self, n_modes: int = 4) -> "Modes":
        """The first ``n_modes`` natural frequencies and mass-normalised mode shapes."""
        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or n_modes < 1:
            raise InputError(f"n_modes = {n_modes!r}; valid: an integer >= 1")
        omegas, kinds = self._find_roots(int(n_modes))
        coeffs = [self._null_vector(w, kinds) for w in omegas]
        return Modes(self, np.array(omegas), coeffs, kinds)

    def _find_roots(self, n: int) -> tuple[list[float], tuple[str, ...]]:
        # an upper bound: start at the lowest segment-only scale and double
        hi = min(s.EI / s.rhoA for s in self.segments) ** 0.5 / max(s.length for s in self.segments) ** 2
        while self.count_below(hi) < n:
            hi *= 2.0
        kinds = self.basis_kinds(hi)  # fixed for the whole search: the determinant stays continuous
        count = lambda w: self.count_below(w, kinds)
        det = lambda w: self.scaled_determinant(w, kinds)
        lo = hi * 1e-6  # βL = 1e-3 of its value at hi: the segment matrices stay well conditioned
        if count(lo) != 0:
            raise InputError(f"modal analysis: a natural frequency lies below {lo:.3g} rad/s; "
                             "check that every stiffness is positive")
        brackets: list[tuple[float, float]] = []
        stack = [(lo, hi, 0, count(hi))]
        while stack:
            a, b, ja, jb = stack.pop()
            if jb - ja == 0 or ja >= n:
                continue
            if jb - ja == 1:
                brackets.append((a, b))
                continue
            m = 0.5 * (a + b)
            if (b - a) <= 1e-14 * b:
                raise RuntimeError(f"modal analysis: {jb - ja} roots within {a:.16g}..{b:.16g} rad/s (repeated root)")
            jm = count(m)
            stack.append((m, b, jm, jb))
            stack.append((a, m, ja, jm))
        brackets.sort()
        roots = []
        for a, b in brackets[:n]:
            fa, fb = det(a), det(b)
            # shrink until the determinant changes sign (exactly one root inside, by the count)
            for _ in range(200):
                if fa * fb < 0:
                    break
                m = 0.5 * (a + b)
                if count(m) == count(a):
                    a, fa = m, det(m)
                else:
                    b, fb = m, det(m)
            else:  # pragma: no cover - would mean a double root of the determinant
                raise RuntimeError(f"modal analysis: no sign change of the determinant in [{a}, {b}] rad/s")
            roots.append(brentq(det, a, b, xtol=1e-15 * b, rtol=4 * np.finfo(float).eps,
                                maxiter=200))
        return roots, kinds

    def _null_vector(self, omega: float, kinds: tuple[str, ...]) -> np.ndarray:
        _, _, vt = np.linalg.svd(self.bc_matrix(omega, kinds))
        return vt[-1]


def _clamped_clamped_count(lam: float) -> int:
    """Clamped–clamped natural frequencies of a uniform segment below ``λ = βL`` (Wittrick–Williams).

    ``J0 = i − (1 − (−1)^i sgn(1 − cos λ cosh λ)) / 2`` with ``i = floor(λ/π)``;
    ``1 − cos λ cosh λ`` is evaluated as ``2e^{−λ} − cos λ (1 + e^{−2λ})`` (same sign), overflow-free.
    """
    i = int(math.floor(lam / math.pi))
    g = 2.0 * math.exp(-lam) - math.cos(lam) * (1.0 + math.exp(-2.0 * lam))
    sgn = 1 if g > 0 else (-1 if g < 0 else 0)
    return i - (1 - (-1) ** i * sgn) // 2


class Modes:
    """Natural frequencies and mass-normalised mode shapes of a :class:`SegmentedBeam`.

    Attributes
    ----------
    omega : ndarray  Circular natural frequencies (rad/s).
    frequency : ndarray  Natural frequencies (Hz).
    """

    def __init__(self, beam: SegmentedBeam, omega: np.ndarray, coeffs: list[np.ndarray], kinds: tuple[str, ...]):
        self.beam = beam
        self._kinds = kinds
        self.omega = omega
        self.frequency = omega / (2 * np.pi)
        nseg = len(beam.segments)
        self._c = [c.reshape(nseg, 4).copy() for c in coeffs]
        for r in range(len(omega)):
            # sign: positive displacement at the first body's node (tip of the primary structure)
            w1 = self._eval_raw(r, beam.node_x[1:2], 0)[0]
            if w1 == 0:
                w1 = self._eval_raw(r, beam.node_x[-1:], 0)[0]
            self._c[r] *= np.sign(w1) or 1.0
            self._c[r] /= math.sqrt(self._mass_products(r, r))

    @property
    def n(self) -> int:
        return len(self.omega)

    def _locate(self, x: np.ndarray):
        end = self.beam.node_x[-1]
        if np.any(x < -1e-12) or np.any(x > end * (1 + 1e-12)):
            raise InputError(f"x outside the beam [0, {end:g}] m")
        starts = self.beam.segment_start
        seg = np.clip(np.searchsorted(starts, x, side="right") - 1, 0, len(self.beam.segments) - 1)
        return seg, x - starts[seg]

    def _eval_raw(self, r: int, x, deriv: int) -> np.ndarray:
        x = np.atleast_1d(np.asarray(x, dtype=float))
        seg, xi = self._locate(x)
        out = np.empty(x.size)
        for k, s in enumerate(self.beam.segments):
            m = seg == k
            if not np.any(m):
                continue
            beta = s.beta(self.omega[r])
            inside = m & (xi <= s.length * (1 + 1e-12))
            out[inside] = s.basis(np.minimum(xi[inside], s.length), beta, deriv, self._kinds[k]) @ self._c[r][k]
            gap = m & ~inside  # on the rigid link after segment k: w = w_end + (x - x_end) θ_end
            if np.any(gap):
                w_end, t_end = self._end(r, k, 0), self._end(r, k, 1)
                dx = xi[gap] - s.length
                out[gap] = w_end + dx * t_end if deriv == 0 else (t_end if deriv == 1 else 0.0)
        return out

    def shape(self, x, deriv: int = 0) -> np.ndarray:
        """Mode shapes (or their ``deriv``-th x-derivative) at ``x`` (m); shape (n_modes, len(x)).

        ``deriv`` 0: displacement (per unit modal coordinate), 1: slope (1/m), 2: curvature (1/m²), 3.
        At a node, the value of the segment that starts there (w and θ are continuous); on a rigid
        link, the rigid motion.
        """
        return np.array([self._eval_raw(r, x, deriv) for r in range(self.n)])

    def _quad(self, s: Segment, beta_r: float, npts: int | None = None):
        lam = beta_r * s.length
        npts = npts or max(48, int(8 * lam) + 16)
        g, wts = np.polynomial.legendre.leggauss(npts)
        return 0.5 * s.length * (g + 1), 0.5 * s.length * wts

    def _mass_products(self, r: int, q: int, segments=None, bodies=None) -> float:
        total = 0.0
        for k, s in enumerate(self.beam.segments):
            if segments is not None and k not in segments:
                continue
            xi, w = self._quad(s, max(s.beta(self.omega[r]), s.beta(self.omega[q])))
            pr = s.basis(xi, s.beta(self.omega[r]), 0, self._kinds[k]) @ self._c[r][k]
            pq = s.basis(xi, s.beta(self.omega[q]), 0, self._kinds[k]) @ self._c[q][k]
            total += s.rhoA * np.sum(w * pr * pq)
        for k, b in enumerate(self.beam.bodies):
            if bodies is not None and k not in bodies:
                continue
            dr = np.array([self._end(r, k, 0), self._end(r, k, 1)])
            dq = np.array([self._end(q, k, 0), self._end(q, k, 1)])
            total += dr @ b.matrix @ dq
        return float(total)

    def _end(self, r: int, k: int, deriv: int) -> float:
        s = self.beam.segments[k]
        return float((s.basis(np.array([s.length]), s.beta(self.omega[r]), deriv, self._kinds[k]) @ self._c[r][k])[0])

    def mass_matrix(self, segments=None, bodies=None) -> np.ndarray:
        """Modal mass matrix ``∫ρA φ_r φ_s + Σ bodies`` (identity for exact mass-normalised modes).

        ``segments``/``bodies``: indices to include (default all), for the part of a structure.
        """
        return np.array([[self._mass_products(r, q, segments, bodies) for q in range(self.n)] for r in range(self.n)])

    def stiffness_matrix(self, segments=None, clamp: bool = True) -> np.ndarray:
        """Modal stiffness ``∫EI φ_r'' φ_s'' + k_clamp φ_r'(0) φ_s'(0)`` (diag(ω²) for exact modes).

        ``segments``: indices to include (default all); ``clamp``: include the clamp spring.
        """
        n = self.n
        K = np.zeros((n, n))
        for k, s in enumerate(self.beam.segments):
            if segments is not None and k not in segments:
                continue
            xi, w = self._quad(s, s.beta(self.omega[-1]))
            c = np.array([s.basis(xi, s.beta(self.omega[r]), 2, self._kinds[k]) @ self._c[r][k] for r in range(n)])
            K += s.EI * (c * w) @ c.T
        if clamp and not math.isinf(self.beam.clamp_stiffness):
            t0 = self.shape([0.0], 1)[:, 0]
            K += self.beam.clamp_stiffness * np.outer(t0, t0)
        return K

    def node_values(self) -> np.ndarray:
        """(w, θ) of every mode at every body node; shape (n_modes, n_bodies, 2)."""
        return np.array([[[self._end(r, k, 0), self._end(r, k, 1)] for k in range(len(self.beam.bodies))]
                         for r in range(self.n)])

    def base_participation(self) -> np.ndarray:
        r"""Participation factors for a base translation (kg per unit modal coordinate):
        :math:`\Gamma_r = \int \rho A \phi_r dx + \sum_b (m_b \phi_r + S_b \phi_r')` (Eq. 11 with offsets).

        The modal force of a base acceleration ``a_g`` is ``-Γ_r a_g``.
        """
        out = np.zeros(self.n)
        for r in range(self.n):
            for k, s in enumerate(self.beam.segments):
                xi, w = self._quad(s, s.beta(self.omega[r]))
                out[r] += s.rhoA * np.sum(w * (s.basis(xi, s.beta(self.omega[r]), 0, self._kinds[k]) @ self._c[r][k]))
            for k, b in enumerate(self.beam.bodies):
                out[r] += b.mass * self._end(r, k, 0) + b.first_moment * self._end(r, k, 1)
        return out

    def point_participation(self, x: float) -> np.ndarray:
        """Modal force per unit point force at ``x`` (m): ``φ_r(x)`` (dimensionless per kg^½ normalisation)."""
        return self.shape([x], 0)[:, 0]

    def effective_masses(self) -> np.ndarray:
        """Effective modal masses Γ_r² (kg); their sum tends to the total mass."""
        return self.base_participation() ** 2

    def _modal_denominator(self, freq_hz, zeta) -> np.ndarray:
        w = 2 * np.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))
        z = np.broadcast_to(np.asarray(zeta, dtype=float), (self.n,))
        if np.any(z < 0) or np.any(~np.isfinite(z)):
            raise InputError(f"zeta = {zeta!r}; valid: finite modal damping ratios >= 0")
        wr = self.omega[:, None]
        return wr**2 - w[None, :] ** 2 + 2j * z[:, None] * wr * w[None, :]

    def frf_force(self, x_in: float, x_out: float, freq_hz, zeta) -> np.ndarray:
        r"""Receptance (m/N): displacement at ``x_out`` per unit harmonic point force at ``x_in``.

        :math:`H(\omega) = \sum_r \phi_r(x_{out})\phi_r(x_{in}) / (\omega_r^2 - \omega^2 + 2 i \zeta_r \omega_r \omega)`
        (Eq. 10 in steady state, modal damping ``zeta`` scalar or per mode).
        """
        num = self.shape([x_out])[:, 0] * self.shape([x_in])[:, 0]
        return np.sum(num[:, None] / self._modal_denominator(freq_hz, zeta), axis=0)

    def frf_base(self, x_out: float, freq_hz, zeta) -> np.ndarray:
        r"""Absolute acceleration at ``x_out`` per unit harmonic base acceleration (dimensionless).

        Relative coordinates obey :math:`\ddot\eta_r + 2\zeta\omega_r\dot\eta_r + \omega_r^2\eta_r = -\Gamma_r a_g`
        (Eqs. 10–11), so :math:`a(x)/a_g = 1 + \sum_r \phi_r(x)\,\omega^2\Gamma_r/(\omega_r^2-\omega^2+2i\zeta\omega_r\omega)`.
        """
        w2 = (2 * np.pi * np.atleast_1d(np.asarray(freq_hz, dtype=float))) ** 2
        num = self.shape([x_out])[:, 0] * self.base_participation()
        return 1.0 + np.sum(num[:, None] * w2[None, :] / self._modal_denominator(freq_hz, zeta), axis=0)
