"""Grinding task pieces against independent geometry: closed-form distances and areas."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

import dhkin
from dhkin.planning import (
    HalfSpace,
    Sphere,
    distance,
    segment_halfspace_distance,
    segment_sphere_distance,
)
from dhkin_envs.tasks.grind import collision, draw, material, profile, reference
from dhkin_envs.tasks.grind.profile import Profile
from dhkin_envs.tasks.grind.tool import DISC_RADIUS, SHANK_RADIUS, with_tool

ARM = with_tool(dhkin.load_robot("planar2r"))


def _line(a=(0.3, -0.5), angle=0.2, length=0.15) -> Profile:
    t = np.array([[math.cos(angle), math.sin(angle)]])
    n = np.array([[-math.sin(angle), math.cos(angle)]])
    return Profile(np.array([a]), t, n, np.array([0.0]), np.array([length]))


def _arc(centre=(0.4, -0.6), radius=0.1, start_angle=2.0, turn=-1.0, length=0.15) -> Profile:
    """An arc about ``centre`` starting at polar angle ``start_angle``, turning by ``turn``."""
    n = np.array([[math.cos(start_angle), math.sin(start_angle)]])
    t = turn * np.array([[-math.sin(start_angle), math.cos(start_angle)]])
    a = np.array(centre)[None] + radius * n
    return Profile(a, t, n, np.array([1.0 / radius]), np.array([length]))


def _stack(*profs: Profile) -> Profile:
    return Profile(*(np.concatenate(f) for f in zip(*profs, strict=True)))


def _torch(prof: Profile) -> Profile:
    return Profile(*(torch.from_numpy(np.asarray(x)) for x in prof))


# ---------------------------------------------------------------------------- profile


def test_line_frame_is_the_closed_form():
    prof = _line()
    u = np.array([[0.0, 0.05, 0.15]])
    p, t, n = profile.frame_at(prof, u)
    np.testing.assert_allclose(p[0], prof.start + u[0, :, None] * prof.tangent, atol=1e-15)
    np.testing.assert_allclose(t[0], np.repeat(prof.tangent, 3, 0), atol=1e-15)
    np.testing.assert_allclose(n[0], np.repeat(prof.normal, 3, 0), atol=1e-15)


@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_arc_frame_lies_on_the_circle(turn):
    centre, radius, start = np.array([0.4, -0.6]), 0.1, 2.0
    prof = _arc(tuple(centre), radius, start, turn)
    u = np.linspace(0.0, 0.15, 7)[None]
    p, t, n = profile.frame_at(prof, u)
    ang = start + turn * u[0] / radius  # polar angle about the centre
    want = centre + radius * np.stack((np.cos(ang), np.sin(ang)), -1)
    np.testing.assert_allclose(p[0], want, atol=1e-14)
    np.testing.assert_allclose(n[0], (want - centre) / radius, atol=1e-14)
    np.testing.assert_allclose((t * n).sum(-1), 0.0, atol=1e-14)
    # the tangent is the derivative of the point (central differences)
    h = 1e-6
    dp = (profile.frame_at(prof, u + h)[0] - profile.frame_at(prof, u - h)[0]) / (2 * h)
    np.testing.assert_allclose(dp, t, atol=1e-8)


@settings(max_examples=40, deadline=None)
@given(
    u=st.floats(0.0, 0.15),
    h=st.floats(-0.02, 0.05),
    arc=st.booleans(),
)
def test_project_and_signed_distance_invert_the_frame(u, h, arc):
    prof = _arc() if arc else _line()
    p, _, n = profile.frame_at(prof, np.array([[u]]))
    c = p[:, 0] + h * n[:, 0]
    np.testing.assert_allclose(profile.project(prof, c), [u], atol=1e-12)
    np.testing.assert_allclose(profile.signed_distance(prof, c), [h], atol=1e-12)


def test_signed_distance_equals_dhkin_planning_obstacles():
    rng = np.random.default_rng(0)
    for prof in (_line(), _arc()):
        obs = profile.obstacle(prof)
        assert isinstance(obs, Sphere if prof.curvature[0] > 0 else HalfSpace)
        pts = rng.uniform(-1, 1, (20, 2))
        p3 = torch.from_numpy(np.concatenate((pts, np.zeros((20, 1))), 1))
        want = obs.segment_distance(p3, p3).numpy()
        rep = Profile(*(np.repeat(x, 20, 0) for x in prof))
        np.testing.assert_allclose(profile.signed_distance(rep, pts), want, atol=1e-12)


def test_from_ends_recovers_the_profile():
    profs = _stack(_line(), _arc(turn=1.0), _arc(turn=-1.0, radius=0.06, length=0.12))
    b, nb = profile.end_point(profs)
    back = profile.from_ends(profs.start, b, profs.normal, nb, profs.curvature)
    for got, want in zip(back, profs, strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)
    tback = profile.from_ends(
        *(torch.from_numpy(x) for x in (profs.start, b, profs.normal, nb)),
        torch.from_numpy(profs.curvature),
    )
    for got, want in zip(tback, profs, strict=True):
        np.testing.assert_allclose(got.numpy(), want, atol=1e-12)


def test_numpy_and_torch_agree():
    profs = _stack(_line(), _arc())
    u = np.array([[0.01, 0.1], [0.02, 0.07]])
    c = np.array([[0.35, -0.45], [0.3, -0.4]])
    tp = _torch(profs)
    for f_np, f_t in zip(
        profile.frame_at(profs, u), profile.frame_at(tp, torch.from_numpy(u)), strict=True
    ):
        np.testing.assert_allclose(f_t.numpy(), f_np, atol=1e-14)
    tc = torch.from_numpy(c)
    np.testing.assert_allclose(profile.project(tp, tc).numpy(), profile.project(profs, c))
    np.testing.assert_allclose(
        profile.signed_distance(tp, tc).numpy(), profile.signed_distance(profs, c)
    )


# -------------------------------------------------------------------------- collision


@settings(max_examples=40, deadline=None)
@given(
    seg=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4),
    radius=st.floats(0.0, 0.05),
    arc=st.booleans(),
)
def test_clearance_equals_dhkin_planning(seg, radius, arc):
    prof = _arc() if arc else _line()
    p0 = np.array([[seg[:2]]])
    p1 = np.array([[seg[2:]]])
    got = collision.clearance(prof, p0, p1, np.array([radius]))
    a3 = torch.tensor([[*seg[:2], 0.0]], dtype=torch.float64)
    b3 = torch.tensor([[*seg[2:], 0.0]], dtype=torch.float64)
    obs = profile.obstacle(prof)
    if isinstance(obs, Sphere):
        want = segment_sphere_distance(a3, b3, obs.center, obs.radius)
    else:
        want = segment_halfspace_distance(a3, b3, obs.normal, obs.offset)
    np.testing.assert_allclose(got[0], want.numpy() - radius, atol=1e-12)
    tgot = collision.clearance(
        _torch(prof),
        torch.from_numpy(p0),
        torch.from_numpy(p1),
        torch.tensor([radius], dtype=torch.float64),
    )
    np.testing.assert_allclose(tgot.numpy(), got, atol=1e-14)


def test_clearance_hand_values():
    # a segment parallel to the floor y = 0 at height 0.1, radius 0.03: clear by 0.07
    floor = Profile(
        np.array([[0.0, 0.0]]),
        np.array([[1.0, 0.0]]),
        np.array([[0.0, 1.0]]),
        np.array([0.0]),
        np.array([0.1]),
    )
    got = collision.clearance(
        floor, np.array([[[-1.0, 0.1]]]), np.array([[[1.0, 0.1]]]), np.array([0.03])
    )
    np.testing.assert_allclose(got, [[0.07]], atol=1e-15)
    # a segment passing 0.2 from a disc of radius 0.1 centred at the origin (3-4-5 geometry)
    disc = _arc(centre=(0.0, 0.0), radius=0.1, start_angle=0.0)
    got = collision.clearance(
        disc, np.array([[[0.3, -1.0]]]), np.array([[[0.3, 1.0]]]), np.array([0.01])
    )
    np.testing.assert_allclose(got, [[0.19]], atol=1e-15)
    got = collision.clearance(
        disc, np.array([[[0.3, 0.4]]]), np.array([[[0.3, 1.0]]]), np.array([0.0])
    )
    np.testing.assert_allclose(got, [[0.4]], atol=1e-15)


# --------------------------------------------------------------------------- material


def _flat(length=0.1) -> Profile:
    return Profile(
        np.array([[0.0, 0.0]]),
        np.array([[1.0, 0.0]]),
        np.array([[0.0, 1.0]]),
        np.array([0.0]),
        np.array([length]),
    )


def test_cells_cover_the_path():
    cells, h = material.make_cells(_stack(_flat(0.1), _line(length=0.1234)))
    assert cells.mask.sum(-1).tolist() == [100, 124]
    np.testing.assert_allclose(cells.width * cells.mask.sum(-1), [0.1, 0.1234])
    np.testing.assert_array_equal(h[cells.mask], material.LAYER)
    np.testing.assert_array_equal(h[~cells.mask], 0.0)
    np.testing.assert_allclose(cells.point[0, :100, 0], (np.arange(100) + 0.5) * 0.001)


def test_cut_is_the_disc_lower_edge():
    cells, h = material.make_cells(_flat())
    r, b = DISC_RADIUS, DISC_RADIUS + 0.0005  # lowest point 0.5 mm above the profile
    new = material.cut(h, cells, np.array([[0.05, b]]), r)
    x = cells.point[0, :, 0] - 0.05
    edge = np.where(np.abs(x) < r, b - np.sqrt(np.clip(r * r - x * x, 0, None)), np.inf)
    want = np.where(cells.mask[0], np.minimum(material.LAYER, edge), 0.0)
    np.testing.assert_allclose(new[0], want, atol=1e-15)
    # removed area against the circular segment below y = LAYER, r² acos(d/r) - d sqrt(r² - d²)
    d = b - material.LAYER
    segment = r * r * math.acos(d / r) - d * math.sqrt(r * r - d * d)
    removed = material.full_area(cells) - material.layer_area(new, cells)
    np.testing.assert_allclose(removed, [segment], rtol=0.01)


def test_sweep_removes_half_the_layer_when_cutting_half_deep():
    cells, h = material.make_cells(_flat())
    for x in np.arange(0.0, 0.1001, 0.0005):  # the disc's lowest point 1 mm above the profile
        h = material.cut(h, cells, np.array([[x, DISC_RADIUS + 0.001]]), DISC_RADIUS)
    np.testing.assert_allclose(h[0, :100], 0.001, atol=1e-6)
    np.testing.assert_allclose(material.removed_fraction(h, cells), [0.5], atol=1e-3)


def test_layer_area_of_an_arc_is_the_annular_sector():
    radius, length = 0.08, 0.15
    cells, h = material.make_cells(_arc(radius=radius, length=length))
    T = material.LAYER
    sector = 0.5 * (length / radius) * ((radius + T) ** 2 - radius**2)
    np.testing.assert_allclose(material.full_area(cells), [sector], rtol=1e-12)
    np.testing.assert_allclose(material.layer_area(h, cells), [sector], rtol=1e-12)
    np.testing.assert_allclose(material.removed_fraction(h * 0.0, cells), [1.0])
    # cutting below the profile removes no more than the layer
    np.testing.assert_allclose(material.removed_fraction(h * 0.0 - 0.001, cells), [1.0])


def test_sample_heights_interpolates_and_is_zero_beyond_the_ends():
    prof = _stack(_flat(0.1), _flat(0.05))
    cells, h = material.make_cells(prof)
    u_cells = (np.arange(material.MAX_CELLS) + 0.5) * cells.width[:, None]
    h = np.where(cells.mask, 0.002 * u_cells / 0.1, 0.0)  # a ramp: height linear in u
    u = np.array([0.0102, 0.03])
    got = material.sample_heights(h, cells, u, 0.005, 16, prof.length)
    us = u[:, None] + 0.005 * (np.arange(16) + 1)
    want = np.where(us <= prof.length[:, None], 0.002 * us / 0.1, 0.0)
    # linear inside the cell centres; the half cells at the ends hold the end cells' heights
    inside = us <= prof.length[:, None] - cells.width[:, None] / 2
    np.testing.assert_allclose(got[inside], want[inside], atol=1e-12)
    np.testing.assert_array_equal(got[us > prof.length[:, None]], 0.0)
    tgot = material.sample_heights(
        torch.from_numpy(h),
        material.Cells(*(torch.from_numpy(np.asarray(x)) for x in cells)),
        torch.from_numpy(u),
        0.005,
        16,
        torch.from_numpy(prof.length),
    )
    np.testing.assert_allclose(tgot.numpy(), got, atol=1e-15)


def test_cut_gradient_flows_to_the_disc_centre():
    cells, h = material.make_cells(_flat())
    tc = material.Cells(*(torch.from_numpy(np.asarray(x)) for x in cells))
    c = torch.tensor([[0.05, DISC_RADIUS + 0.0005]], dtype=torch.float64, requires_grad=True)
    area = material.layer_area(material.cut(torch.from_numpy(h), tc, c, DISC_RADIUS), tc)
    (g,) = torch.autograd.grad(area.sum(), c)
    assert torch.isfinite(g).all()
    # raising the disc leaves more material: d area / d height = the cut chord's width
    # (on 1 mm cells: the width of the cells under it, within a cell at either end)
    d = DISC_RADIUS + 0.0005 - material.LAYER
    chord = 2 * math.sqrt(DISC_RADIUS**2 - d**2)
    assert abs(g[0, 1].item() - chord) <= 2 * material.CELL
    assert abs(g[0, 0].item()) <= 2 * material.CELL * material.LAYER  # symmetric cut


# ------------------------------------------------------------------------------ draws


def test_draws_are_valid_workpieces():
    shapes = set()
    for seed in range(15):
        d = draw.draw_workpiece(np.random.default_rng(seed), ARM)
        prof = d.profile
        shapes.add(d.shape)
        assert 0.10 <= prof.length[0] <= 0.20
        u = np.linspace(0.0, prof.length[0], 2001)[None]
        p, _, n = profile.frame_at(prof, u)
        dist = np.linalg.norm(p[0], axis=-1)
        assert dist.min() >= draw.MIN_REACH - 1e-12 and dist.max() <= draw.MAX_REACH + 1e-12
        lo, hi = draw.distance_range(prof)
        assert lo <= dist.min() + 1e-12 and hi >= dist.max() - 1e-12
        assert lo >= dist.min() - 1e-7 and hi <= dist.max() + 1e-7
        assert ((-(p * n).sum(-1)) > 0).all()  # the base lies on the normal's side
        if d.shape == 2:
            assert prof.curvature[0] >= 2.0 - 1e-12 and prof.curvature[0] <= 20.0 + 1e-12
        else:
            assert prof.curvature[0] == 0.0
        if d.shape == 0:
            np.testing.assert_allclose(prof.normal[0], [0.0, 1.0], atol=1e-12)
        # the start: the disc centre one radius above A, elbow up, every capsule clear
        q = torch.from_numpy(d.q_path)
        tip = ARM.fk(q[0])[:2, 3].numpy()
        np.testing.assert_allclose(tip, prof.start[0] + DISC_RADIUS * prof.normal[0], atol=1e-9)
        clear = distance(ARM, q, profile.obstacle(prof), tool_radius=SHANK_RADIUS)[..., 0]
        assert bool((clear[:, :2] > draw.CLEARANCE).all())
        assert bool((clear[:, 2] > draw.SHANK_CLEARANCE).all())
        # the shank's end is the disc centre, one disc radius above the profile
        assert clear[0, 2].item() <= DISC_RADIUS - SHANK_RADIUS + 1e-12
        assert bool((q[:, 1] <= 0).all())  # elbow up for this plain arm
    assert shapes == {0, 1, 2}


def test_draws_are_reproducible():
    a = draw.draw_workpiece(np.random.default_rng(7), ARM)
    b = draw.draw_workpiece(np.random.default_rng(7), ARM)
    for x, y in zip(a.profile, b.profile, strict=True):
        np.testing.assert_array_equal(x, y)


def test_distance_range_hand_value():
    # the line y = -0.5 from x = -0.1 to 0.1: nearest 0.5 (foot of the base), farthest sqrt(0.26)
    prof = Profile(
        np.array([[-0.1, -0.5]]),
        np.array([[1.0, 0.0]]),
        np.array([[0.0, 1.0]]),
        np.array([0.0]),
        np.array([0.2]),
    )
    lo, hi = draw.distance_range(prof)
    assert lo == pytest.approx(0.5) and hi == pytest.approx(math.sqrt(0.26))
    # an arc of radius 0.1 about (0, -0.7) through its top: nearest 0.6 at the top
    arc = _arc(centre=(0.0, -0.7), radius=0.1, start_angle=math.pi / 2 + 0.5, turn=-1.0, length=0.1)
    lo, hi = draw.distance_range(arc)
    assert lo == pytest.approx(0.6)


# -------------------------------------------------------------------------- reference


def test_offset_trajectory_runs_along_the_offset_profile_at_speed():
    profs = _stack(_line(), _arc(turn=1.0), _arc(turn=-1.0))
    u = np.array([0.03, 0.07, 0.12])
    v = np.array([0.02, 0.05, 0.1])
    tr = reference.offset_trajectory(
        _torch(profs), torch.from_numpy(u), torch.from_numpy(v), DISC_RADIUS
    )
    p, t, n = profile.frame_at(profs, u[:, None])
    np.testing.assert_allclose(
        tr.pose[:, 0, :2, 3].numpy(), (p + DISC_RADIUS * n)[:, 0], atol=1e-12
    )
    np.testing.assert_allclose(tr.twist[:, 0, :2].numpy(), v[:, None] * t[:, 0], atol=1e-12)
    np.testing.assert_allclose(tr.speed[:, 0].numpy(), v, atol=1e-12)
