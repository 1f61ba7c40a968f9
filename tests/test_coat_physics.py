"""Coat prediction physics (issue 13): oracles from mass balance and closed forms, no tuning.

Every expected value comes from physics: the volume a gun delivers (flow x solids x efficiency
x spray-on time), the film of a raster far from its edges (solids rate / (speed x pitch)), the
closed-form line integral of the footprint, and the geometry of a shadow.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from planner.coat import (
    DepositOptions,
    DoubleBeta,
    Gaussian,
    GunParameters,
    SprayTrajectory,
    Surface,
    fit_stripe,
    optimal_pitch,
    predict,
    raster_cv,
    straight_stroke,
    stripe_profile,
)
from planner.coat.calibrate import synthetic_stripe
from planner.coat.trajectory import raster_trajectory
from robots.errors import InfeasibleError

H0 = 0.2  # m, the guns' reference standoff in these tests (the default gun's)
GAUSS = GunParameters(model=Gaussian(0.025, 0.0125))
BETA = GunParameters(
    model=DoubleBeta.from_angles(math.radians(30.0), math.radians(15.0), 2.2, 1.6, H0)
)
GUNS = pytest.mark.parametrize("gun", [GAUSS, BETA], ids=["gaussian", "double_beta"])


def plate(size=(1.2, 0.6), res=0.004, centre=(0.0, 0.0, 0.0)) -> Surface:
    """A flat plate z = centre[2], normal +z (facing a gun above it)."""
    return Surface.panel(centre, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], size, res)


def stroke(speed: float = 0.2, length: float = 0.8, y: float = 0.0) -> SprayTrajectory:
    """A straight stroke along x at the reference standoff above z = 0, spraying down."""
    return straight_stroke([-0.5 * length, y, H0], [1.0, 0, 0], [0, 0, -1.0], length, speed)


def centre_line(surface: Surface, film: np.ndarray, x: float = 0.0):
    """Offsets y (m) and film (m) of the vertices on the line x = ``x``, sorted by y."""
    on = np.abs(surface.vertices[:, 0] - x) < 1e-9
    order = np.argsort(surface.vertices[on, 1])
    return surface.vertices[on, 1][order], film[on][order]


# ----------------------------------------------------------------------------- the models
@GUNS
def test_footprint_integrates_to_one_and_line_integral_is_its_marginal(gun) -> None:
    m = gun.model
    ra, rb = m.reach()
    n = 1500  # midpoint rule on the footprint's box
    u = (np.arange(n) + 0.5) / n * 2.0 * ra - ra
    v = (np.arange(n) + 0.5) / n * 2.0 * rb - rb
    dens = m.density(u[:, None], v[None, :])
    du, dv = 2.0 * ra / n, 2.0 * rb / n
    assert dens.sum() * du * dv == pytest.approx(1.0, abs=2e-3)  # Gaussian: 4-sigma box
    np.testing.assert_allclose(
        m.line_integral(u), dens.sum(axis=1) * dv, rtol=0, atol=2e-3 * m.line_integral(0.0)
    )


# ----------------------------------------------------------------------------- mass balance
@GUNS
def test_mass_balance_on_a_large_plate(gun) -> None:
    """Deposited volume = flow x solids x efficiency x spray-on time within 1 %."""
    surf = plate(size=(1.0, 0.6), res=0.005)
    traj = raster_trajectory([0.0, 0.0, 0.0], 0.5, 0.05, 4, H0, 0.25)
    res = predict(traj, surf, gun)
    delivered = gun.flow_rate * gun.solids_fraction * gun.transfer_efficiency * traj.spray_time()
    assert traj.spray_time() == pytest.approx(4 * 0.5 / 0.25)  # the gun is off on the turns
    assert res.deposited_volume == pytest.approx(delivered, rel=0.01)


def test_mass_balance_on_a_tilted_plate_checks_the_distance_and_cosine_factors() -> None:
    """A plate tilted 30 deg under a vertical spray: every footprint point sees another distance
    and incidence, yet the inverse-square and cosine factors conserve the volume."""
    a = math.radians(30.0)
    normal = np.array([-math.sin(a), 0.0, math.cos(a)])
    surf = Surface.panel([0, 0, 0], normal, [math.cos(a), 0, math.sin(a)], (1.0, 0.5), 0.004)
    traj = straight_stroke([-0.1, 0.0, H0], [1.0, 0, 0], [0, 0, -1.0], 0.2, 0.2)
    res = predict(traj, surf, GAUSS)
    assert res.deposited_volume == pytest.approx(res.sprayed_volume, rel=0.01)


# ----------------------------------------------------------------------------- speed
@GUNS
def test_half_the_speed_gives_twice_the_film(gun) -> None:
    surf = plate()
    fast = predict(stroke(0.2), surf, gun).thickness
    slow = predict(stroke(0.1), surf, gun).thickness
    reach = max(gun.model.reach())
    middle = (np.abs(surf.vertices[:, 0]) < 0.4 - 2.0 * reach) & (fast > 0.05 * fast.max())
    assert middle.sum() > 100
    np.testing.assert_allclose(slow[middle] / fast[middle], 2.0, rtol=0.01)


# ----------------------------------------------------------------------------- stripe
@GUNS
def test_stripe_cross_section_matches_the_line_integral(gun) -> None:
    surf = plate(res=0.002)
    res = predict(stroke(0.25), surf, gun)
    y, film = centre_line(surf, res.thickness)
    expect = stripe_profile(gun, y, 0.25, H0)
    inside = expect > 0.02 * expect.max()
    err = np.abs(film[inside] - expect[inside]) / expect.max()
    assert err.max() < 0.02


def test_stripe_at_another_standoff_widens_and_thins_as_the_cone_says() -> None:
    """At 1.25 h0 the cross-section is the h0 one widened by 1.25 and lowered by 1/1.25."""
    surf = plate(res=0.002)
    h = 1.25 * H0
    traj = straight_stroke([-0.4, 0.0, h], [1.0, 0, 0], [0, 0, -1.0], 0.8, 0.25)
    y, film = centre_line(surf, predict(traj, surf, GAUSS).thickness)
    near = stripe_profile(GAUSS, y / 1.25, 0.25, H0) / 1.25
    assert np.abs(film - near).max() < 0.02 * near.max()


# ----------------------------------------------------------------------------- uniformity
def test_raster_at_the_gaussian_optimal_pitch_is_uniform() -> None:
    pitch = optimal_pitch(GAUSS)
    assert raster_cv(GAUSS.model, pitch) <= raster_cv(GAUSS.model, 0.5 * pitch) + 0.005 + 1e-12
    passes, length, speed = 10, 0.5, 0.4
    traj = raster_trajectory([0.0, 0.0, 0.0], length, pitch, passes, H0, speed)
    surf = plate(size=(0.8, 0.7), res=0.005)
    film = predict(traj, surf, GAUSS).thickness
    reach = max(GAUSS.model.reach())
    band = 0.5 * (passes - 1) * pitch - reach  # away from the first and last pass
    central = (np.abs(surf.vertices[:, 0]) < 0.5 * length - reach) & (
        np.abs(surf.vertices[:, 1]) < band
    )
    t = film[central]
    assert central.sum() > 500
    assert t.std() / t.mean() < 0.05
    # and the film is the mass balance of one pitch: solids rate / (speed x pitch)
    assert t.mean() == pytest.approx(GAUSS.solids_rate / (speed * pitch), rel=0.01)


def test_double_beta_pitch_is_a_minimum_of_the_cv() -> None:
    pitch = optimal_pitch(BETA)
    grid = np.linspace(0.05, 1.0, 200) * 2.0 * BETA.model.reach()[0]
    best = min(raster_cv(BETA.model, p) for p in grid)
    assert raster_cv(BETA.model, pitch) <= best + 0.005 + 1e-9
    assert all(raster_cv(BETA.model, p) > best + 0.005 for p in grid if p > pitch * 1.01)


# ----------------------------------------------------------------------------- numerics
def test_time_steps_converge() -> None:
    """A 20 Hz trajectory (10 mm per sample): the sub-steps converge to the fine answer."""
    surf = plate(res=0.004)
    coarse = straight_stroke([-0.4, 0.0, H0], [1.0, 0, 0], [0, 0, -1.0], 0.8, 0.2, rate=20.0)
    films = [
        predict(coarse, surf, GAUSS, DepositOptions(step_fraction=f)).thickness
        for f in (1.0, 0.2, 0.1, 0.05)
    ]
    peak = films[-1].max()
    diffs = [np.abs(a - films[-1]).max() / peak for a in films[:-1]]
    assert diffs[0] > diffs[1] > diffs[2]
    assert diffs[2] < 1e-3


def test_memory_blocks_do_not_change_the_answer() -> None:
    surf = plate(res=0.005)
    traj = raster_trajectory([0.0, 0.0, 0.0], 0.5, 0.05, 4, H0, 0.2)
    big = predict(traj, surf, GAUSS).thickness
    small = predict(traj, surf, GAUSS, DepositOptions(max_block=1000)).thickness
    # the float32 footprint box test rounds about another origin: 1e-5 of the peak at most
    np.testing.assert_allclose(small, big, rtol=0.0, atol=1e-4 * big.max())


# ----------------------------------------------------------------------------- occlusion
def test_a_vertex_behind_a_wall_gets_no_paint_with_occlusion() -> None:
    """A roof 100 mm square, 80 mm above the plate, under the gun's stroke: the plate vertex
    below its middle is in the shadow (every ray from the stroke to it crosses the roof)."""
    ground = plate(size=(0.6, 0.4), res=0.01)
    roof = Surface.panel([0, 0, 0.08], [0, 0, 1.0], [1.0, 0, 0], (0.1, 0.1), 0.01)
    surf = Surface.from_arrays(
        np.vstack([ground.vertices, roof.vertices]),
        np.vstack([ground.faces, roof.faces + ground.vertices.shape[0]]),
    )
    traj = straight_stroke([-0.2, 0.0, H0], [1.0, 0, 0], [0, 0, -1.0], 0.4, 0.2)
    free = predict(traj, surf, GAUSS).thickness
    shaded = predict(traj, surf, GAUSS, DepositOptions(occlusion=True)).thickness
    n = ground.vertices.shape[0]
    below = int(np.argmin(np.linalg.norm(surf.vertices[:n], axis=1)))
    assert free[below] > 0.5 * free.max()
    assert shaded[below] == 0.0
    far = np.abs(surf.vertices[:n, 0]) > 0.17  # out of the roof's shadow (but in the spray)
    far_ids = np.flatnonzero(far & (free[:n] > 0.0))
    assert far_ids.size > 10
    # equal up to the float32 rounding of the footprint box (another chunking with occlusion)
    tol = 1e-4 * free.max()
    np.testing.assert_allclose(shaded[far_ids], free[far_ids], rtol=0, atol=tol)
    top = np.arange(n, surf.vertices.shape[0])  # the roof's top is in the open
    np.testing.assert_allclose(shaded[top], free[top], rtol=0, atol=tol)


# ----------------------------------------------------------------------------- calibration
@pytest.mark.parametrize(
    "true",
    [
        GunParameters(flow_rate=2.2e-6, model=Gaussian(0.031, 0.0125)),
        GunParameters(flow_rate=1.8e-6, model=DoubleBeta.from_angles(0.6, 0.26, 2.6, 1.6, H0)),
    ],
    ids=["gaussian", "double_beta"],
)
def test_calibration_recovers_a_synthetic_stripe(true) -> None:
    stripe = synthetic_stripe(true, np.arange(-0.07, 0.0701, 0.004) + 0.003, 0.25, 0.22)
    base = replace(true, flow_rate=1e-6)
    shape = {k: 0.7 * getattr(true.model, k) for k in true.model.stripe_fields}
    if "beta1" in shape:
        shape["beta1"] = 1.5
    base = replace(base, model=replace(true.model, **shape))
    fit = fit_stripe(stripe, base)
    assert fit.gun.flow_rate == pytest.approx(true.flow_rate, rel=0.02)
    for key in true.model.stripe_fields:
        assert getattr(fit.gun.model, key) == pytest.approx(getattr(true.model, key), rel=0.02)
    assert fit.relative_rms < 0.01


# ----------------------------------------------------------------------------- no paint
def test_no_paint_lands_is_infeasible() -> None:
    far = Surface.panel([5.0, 5.0, 0.0], [0, 0, 1.0], [1.0, 0, 0], (0.2, 0.2), 0.01)
    with pytest.raises(InfeasibleError, match="no paint lands"):
        predict(stroke(), far, GAUSS)
    off = replace(stroke(), spans=())
    with pytest.raises(InfeasibleError, match="never on"):
        predict(off, plate(), GAUSS)
