"""Segmented-beam modal analysis: closed-form limits, orthogonality, FE agreement and convergence."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tmpd.sim.beam import RigidBody, Segment, SegmentedBeam, _clamped_clamped_count
from tmpd.sim.errors import InputError
from tmpd.sim.fe import fe_modes
from tmpd.sim.parameters import load_inputs
from tmpd.sim.configs import CONFIGURATIONS
from tmpd.sim.structure import build

UNIT = Segment(1.0, 1.0, 1.0)  # L = EI = rhoA = 1: omega = (beta L)^2


def cantilever(*bodies, **kw):
    return SegmentedBeam((UNIT,), bodies or (RigidBody(),), **kw)


def roots(f, lo, hi, n=20000):
    x = np.linspace(lo, hi, n)
    y = np.array([f(v) for v in x])
    return [brentq(f, a, b) for a, b, ya, yb in zip(x[:-1], x[1:], y[:-1], y[1:]) if ya * yb < 0]


def test_uniform_cantilever_roots():
    lam = np.sqrt(cantilever().modes(4).omega)
    np.testing.assert_allclose(lam[:3], [1.8751, 4.6941, 7.8548], atol=5e-5)
    exact = roots(lambda l: 1 + math.cos(l) * math.cosh(l), 0.5, 12)  # 1 + cos λ cosh λ = 0
    np.testing.assert_allclose(lam, exact[:4], rtol=1e-10)


@pytest.mark.parametrize("mu", [0.1, 1.0, 5.0])
def test_tip_mass_frequency_equation(mu):
    """Cantilever with a tip point mass μ ρAL:
    1 + cos λ cosh λ + μ λ (cos λ sinh λ − sin λ cosh λ) = 0."""
    lam = np.sqrt(cantilever(RigidBody(mu)).modes(4).omega)
    eq = lambda l: (1 + math.cos(l) * math.cosh(l) + mu * l * (math.cos(l) * math.sinh(l) - math.sin(l) * math.cosh(l))) / math.cosh(l)
    np.testing.assert_allclose(lam, roots(eq, 0.2, 12)[:4], rtol=1e-9)


def test_tip_inertia_frequency_equation():
    """Tip mass μ and rotary inertia j (about the tip, per ρAL³): the 2×2 determinant of the tip
    conditions on the clamped-free basis, solved independently of the solver's matrices."""
    mu, j = 0.5, 0.02

    def det(l):
        c, s, ch, sh = math.cos(l), math.sin(l), math.cosh(l), math.sinh(l)
        # w = A (cosh - cos) + B (sinh - sin); conditions w''(1) = l^4 j w'(1), w'''(1) = -l^4 mu w(1) / ... scaled
        w = (ch - c, sh - s)
        w1 = (l * (sh + s), l * (ch - c))
        w2 = (l**2 * (ch + c), l**2 * (sh + s))
        w3 = (l**3 * (sh - s), l**3 * (ch + c))
        r1 = [w2[i] - l**4 * j * w1[i] for i in range(2)]  # EI w'' = ω² J w'   (moment at tip)
        r2 = [w3[i] + l**4 * mu * w[i] for i in range(2)]  # EI w''' = -ω² M w  (shear at tip)
        return (r1[0] * r2[1] - r1[1] * r2[0]) / ch**2

    lam = np.sqrt(cantilever(RigidBody(mu, 0.0, j)).modes(3).omega)
    np.testing.assert_allclose(lam, roots(det, 0.2, 10)[:3], rtol=1e-8)


def test_l2_to_zero_is_single_segment():
    """A vanishing second segment with a body at its tip is that body at the first segment's tip."""
    b1, b2 = RigidBody.from_com(0.3, 0.0, 1e-3), RigidBody.from_com(0.1, 0.0, 2e-4)
    single = cantilever(b1 + b2).modes(3).frequency
    prev = None
    for L2 in (1e-2, 1e-3, 1e-4):
        two = SegmentedBeam((UNIT, Segment(L2, 0.1, 0.1)), (b1, b2)).modes(3).frequency
        err = np.max(np.abs(two / single - 1))
        if prev is not None:
            assert err < prev / 5  # converges as L2 -> 0
        prev = err
    assert prev < 1e-4


def test_splitting_a_uniform_beam_changes_nothing():
    split = SegmentedBeam((Segment(0.37, 1, 1), Segment(0.63, 1, 1)), (RigidBody(), RigidBody())).modes(5)
    np.testing.assert_allclose(split.omega, cantilever().modes(5).omega, rtol=1e-11)


def test_count_matches_dense_scan_on_close_modes():
    """A light absorber tuned to the host puts two roots within 6 % of each other: the count-based search
    finds both, each once, and agrees with a dense sign-change scan of the determinant."""
    host = Segment(0.3, 7.0, 0.33)
    beam = SegmentedBeam((host, Segment(0.15, 7.63e-4, 5.47e-5)),
                         (RigidBody.from_com(0.29, 0, 1e-4), RigidBody.from_com(2.7e-4, 0, 0)))
    m = beam.modes(4)
    assert np.all(np.diff(m.omega) > 0)
    assert m.omega[1] / m.omega[0] - 1 < 0.06
    kinds = beam.basis_kinds(m.omega[3] * 1.05)
    grid = np.geomspace(m.omega[0] * 0.5, m.omega[1] * 1.5, 6001)
    det = np.array([beam.scaled_determinant(w, kinds) for w in grid])
    scan = grid[:-1][np.sign(det[:-1]) != np.sign(det[1:])]
    assert len(scan) == 2
    np.testing.assert_allclose(scan, m.omega[:2], rtol=2 * (grid[1] / grid[0] - 1))
    for k, w in enumerate(m.omega):
        assert beam.count_below(w * (1 - 1e-9)) == k
        assert beam.count_below(w * (1 + 1e-9)) == k + 1


def test_clamped_clamped_count():
    roots_cc = roots(lambda l: (1 - math.cos(l) * math.cosh(l)) / math.cosh(l), 0.5, 30)
    for lam in np.linspace(0.1, 29.9, 600):
        assert _clamped_clamped_count(lam) == sum(r < lam for r in roots_cc)


def general_beam():
    """Two segments, bodies with offsets, a rigid link and an elastic clamp."""
    return SegmentedBeam((Segment(0.3, 7.0, 0.33), Segment(0.15, 0.0763, 0.0547)),
                         (RigidBody.from_com(0.29, 0.016, 8e-5), RigidBody.from_com(0.023, -0.004, 5e-6)),
                         clamp_stiffness=3000.0, links=(0.032,))


def test_orthogonality_with_bodies_links_and_clamp():
    m = general_beam().modes(6)
    M, K = m.mass_matrix(), m.stiffness_matrix()
    off = ~np.eye(6, dtype=bool)
    assert np.max(np.abs(M - np.eye(6))) < 1e-8
    assert np.max(np.abs(K[off])) / np.max(np.diag(K)) < 1e-8
    np.testing.assert_allclose(np.diag(K), m.omega**2, rtol=1e-8)


def test_effective_masses_sum_to_total_mass():
    """Σ Γ_r² tends to the total mass from below (slowly: beam mass by the clamp needs high modes)."""
    beam = general_beam()
    eff = beam.modes(25).effective_masses()
    assert eff.sum() <= beam.total_mass * (1 + 1e-9)
    assert beam.total_mass - eff.sum() < 0.5 * (beam.total_mass - eff[:5].sum())
    assert eff.sum() > 0.99 * beam.total_mass


def test_point_force_static_limit():
    """Σ φ_r(x)² / ω_r² → the static compliance L³/3EI of a uniform cantilever at its tip."""
    m = cantilever().modes(12)
    H0 = m.frf_force(1.0, 1.0, [1e-9], 0.0)[0].real
    assert abs(H0 - 1.0 / 3.0) < 1e-4


def test_fe_agrees_with_exact_on_general_beam():
    exact = general_beam().modes(4).frequency
    fe, _, _ = fe_modes(general_beam(), 4, 40)
    assert np.max(np.abs(fe / exact - 1)) < 5e-4


def test_fe_converges_as_elements_double():
    exact = general_beam().modes(4).frequency
    errs = [np.abs(fe_modes(general_beam(), 4, n)[0] / exact - 1) for n in (2, 4, 8)]
    # Hermite cubics with consistent mass: frequency error ~ h^4 (ratio 16 per halving), until round-off
    for coarse, fine in zip(errs, errs[1:]):
        assert np.all(coarse / fine > 12)


@pytest.mark.parametrize("config", CONFIGURATIONS)
@pytest.mark.parametrize("particles", ["absent", "glued"])
def test_every_configuration_exact_vs_fe(config, particles):
    s = build(load_inputs(), config, particles)
    exact = s.beam.modes(4).frequency
    fe, _, _ = fe_modes(s.beam, 4, 40)
    assert np.max(np.abs(fe / exact - 1)) < 5e-4


def test_fixed_particles_lower_the_tmpd_frequencies():
    inputs = load_inputs()
    free = build(inputs, "tmpd", "detached").beam.modes(2).frequency
    fixed = build(inputs, "tmpd", "glued").beam.modes(2).frequency
    assert np.all(fixed < free)


@pytest.mark.parametrize("field,kw", [
    ("segment length", dict(length=0.0, EI=1.0, rhoA=1.0)),
    ("segment EI", dict(length=1.0, EI=-1.0, rhoA=1.0)),
    ("segment rhoA", dict(length=1.0, EI=1.0, rhoA=float("nan"))),
])
def test_bad_segment_is_input_error(field, kw):
    with pytest.raises(InputError, match=field):
        Segment(**kw)


def test_bad_mode_count_and_body():
    with pytest.raises(InputError, match="n_modes"):
        cantilever().modes(0)
    with pytest.raises(InputError, match="mass"):
        RigidBody(-1.0)
    with pytest.raises(InputError, match="n_modes"):
        fe_modes(cantilever(), 0)
