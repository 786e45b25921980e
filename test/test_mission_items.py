# Copyright 2026 The igwo_planner Authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Map-frame paths <-> MISSION_ITEM_INT items: geodesy, item layout, simplification, compare."""

from dataclasses import replace
import math

from hypothesis import given, settings, strategies as st
from igwo_planner.mission import items as mission_items
from igwo_planner.mission.items import GeoOrigin, MissionConfig, MissionItem
import numpy as np
import pymap3d
import pytest

ZURICH = GeoOrigin(47.397742, 8.545594, 488.0)
ORIGINS = [ZURICH, GeoOrigin(-33.8688, 151.2093, 20.0), GeoOrigin(69.65, 18.96, 5.0),
           GeoOrigin(0.0, -179.99, 0.0), GeoOrigin(-89.0, 0.0, 2800.0)]


@pytest.mark.parametrize('origin', ORIGINS, ids=lambda o: f'{o.lat},{o.lon}')
def test_round_trip_through_int32_is_under_1cm_within_10km(origin: GeoOrigin) -> None:
    rng = np.random.default_rng(7)
    points = rng.uniform(-10_000.0, 10_000.0, (20_000, 2))
    points = points[np.hypot(points[:, 0], points[:, 1]) <= 10_000.0]
    lat, lon = mission_items.map_to_geodetic(points, origin)
    back = mission_items.geodetic_to_map(mission_items.to_deg_e7(lat) / 1e7,
                                         mission_items.to_deg_e7(lon) / 1e7, origin)
    assert np.linalg.norm(back - points, axis=1).max() < 0.01


def test_inverse_is_exact_on_the_tangent_plane_where_the_naive_one_is_not() -> None:
    points = np.array([[10_000.0, 0.0], [0.0, -10_000.0], [7071.0, 7071.0]])
    lat, lon = mission_items.map_to_geodetic(points, ZURICH)
    back = mission_items.geodetic_to_map(lat, lon, ZURICH)
    assert np.abs(back - points).max() < 1e-6
    # geodetic2enu at the origin's height instead of the plane's is off by > 1 cm here,
    # which is why geodetic_to_map solves for u = 0.
    e, n, _ = pymap3d.geodetic2enu(lat, lon, ZURICH.alt, ZURICH.lat, ZURICH.lon, ZURICH.alt)
    assert np.hypot(e - points[:, 0], n - points[:, 1]).max() > 0.01


# WGS84, written out here so that the check below shares nothing with pymap3d.
_A, _F = 6378137.0, 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)


def _ecef(lat: float, lon: float, h: float) -> np.ndarray:
    phi, lam = math.radians(lat), math.radians(lon)
    n = _A / math.sqrt(1.0 - _E2 * math.sin(phi) ** 2)   # prime vertical radius
    return np.array([(n + h) * math.cos(phi) * math.cos(lam),
                     (n + h) * math.cos(phi) * math.sin(lam),
                     (n * (1.0 - _E2) + h) * math.sin(phi)])


def _geodetic(xyz: np.ndarray) -> tuple[float, float]:
    """ECEF to (lat, lon) by the fixed-point iteration on the latitude (to 1e-15 rad)."""
    x, y, z = xyz
    p = math.hypot(x, y)
    phi = math.atan2(z, p * (1.0 - _E2))
    for _ in range(20):
        n = _A / math.sqrt(1.0 - _E2 * math.sin(phi) ** 2)
        h = p / math.cos(phi) - n
        phi = math.atan2(z, p * (1.0 - _E2 * n / (n + h)))
    return math.degrees(phi), math.degrees(math.atan2(y, x))


def _enu_to_geodetic(east: float, north: float, origin: GeoOrigin) -> tuple[float, float]:
    """Convert a point of the tangent plane at `origin` (up = 0) to lat/lon, by hand."""
    phi, lam = math.radians(origin.lat), math.radians(origin.lon)
    e_axis = np.array([-math.sin(lam), math.cos(lam), 0.0])
    n_axis = np.array([-math.sin(phi) * math.cos(lam), -math.sin(phi) * math.sin(lam),
                       math.cos(phi)])
    return _geodetic(_ecef(origin.lat, origin.lon, origin.alt) + east * e_axis
                     + north * n_axis)


@pytest.mark.parametrize('origin', ORIGINS[:4], ids=lambda o: f'{o.lat},{o.lon}')
def test_geodesy_matches_an_independent_ellipsoidal_computation(origin: GeoOrigin) -> None:
    """Not a round trip: lat/lon computed here from WGS84's constants alone."""
    points = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0], [-2500.0, 7000.0],
                       [9000.0, -4000.0]])
    lat, lon = mission_items.map_to_geodetic(points, origin)
    for (east, north), got_lat, got_lon in zip(points, lat, lon, strict=True):
        want_lat, want_lon = _enu_to_geodetic(east, north, origin)
        assert got_lat == pytest.approx(want_lat, abs=1e-10)   # 1e-10 deg: about 0.01 mm
        assert math.remainder(got_lon - want_lon, 360.0) == pytest.approx(0.0, abs=1e-10)
    back = mission_items.geodetic_to_map(
        *np.array([_enu_to_geodetic(e, n, origin) for e, n in points]).T, origin)
    assert np.abs(back - points).max() < 1e-4


def test_one_kilometre_north_is_the_meridian_arc() -> None:
    """A textbook figure: 1 km north at 45 degrees is 1000 / M rad, M = a(1-e2)/W^3."""
    origin = GeoOrigin(45.0, 0.0, 0.0)
    meridian = _A * (1.0 - _E2) / (1.0 - _E2 * 0.5) ** 1.5   # 6367381.8 m at 45 degrees
    assert meridian == pytest.approx(6_367_381.8, abs=0.1)
    lat, lon = mission_items.map_to_geodetic([[0.0, 1000.0]], origin)
    # The plane leaves the ellipsoid by 1000^2 / 2R = 8 cm: that shortens the arc by 1e-8.
    assert lat[0] - 45.0 == pytest.approx(math.degrees(1000.0 / meridian), rel=1e-6)
    assert lon[0] == pytest.approx(0.0, abs=1e-12)


def test_east_and_north_are_rep103_x_and_y() -> None:
    lat, lon = mission_items.map_to_geodetic([[100.0, 0.0], [0.0, 100.0]], ZURICH)
    assert lon[0] > ZURICH.lon and lat[0] == pytest.approx(ZURICH.lat, abs=1e-6)
    assert lat[1] > ZURICH.lat and lon[1] == pytest.approx(ZURICH.lon, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(lat=st.floats(-85.0, 85.0), lon=st.floats(-180.0, 180.0),
       x=st.floats(-10_000.0, 10_000.0), y=st.floats(-10_000.0, 10_000.0))
def test_round_trip_property(lat: float, lon: float, x: float, y: float) -> None:
    origin = GeoOrigin(lat, lon, 100.0)
    items = mission_items.path_to_items([[x, y]], MissionConfig(origin, simplify=False))
    back = mission_items.items_to_path(items, origin)
    assert np.hypot(back[0, 0] - x, back[0, 1] - y) < 0.01


def _path() -> np.ndarray:
    return np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]])


def test_px4_items_layout() -> None:
    config = MissionConfig(ZURICH, altitude=15.0, acceptance_radius=2.0, hold_time=1.5,
                           simplify=False)
    items = mission_items.path_to_items(_path(), config)
    assert [item.seq for item in items] == list(range(5))
    assert [item.current for item in items] == [1, 0, 0, 0, 0]
    for item in items:
        assert item.command == mission_items.MAV_CMD_NAV_WAYPOINT
        assert item.frame == mission_items.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
        assert (item.param1, item.param2, item.param3) == (1.5, 2.0, 0.0)
        assert math.isnan(item.param4)  # PX4: NaN yaw keeps the heading mode
        assert item.z == 15.0 and item.autocontinue == 1
    assert items[0].x == round(ZURICH.lat * 1e7) and items[0].y == round(ZURICH.lon * 1e7)
    back = mission_items.items_to_path(items, ZURICH)
    assert np.abs(back - _path()).max() < 0.01


def test_takeoff_first_and_rtl_or_land_last() -> None:
    config = MissionConfig(ZURICH, altitude=12.0, takeoff=True, takeoff_altitude=5.0,
                           end='rtl')
    items = mission_items.path_to_items(_path(), config)
    assert items[0].command == mission_items.MAV_CMD_NAV_TAKEOFF and items[0].z == 5.0
    assert (items[0].x, items[0].y) == (items[1].x, items[1].y)
    assert items[-1].command == mission_items.MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert items[-1].frame == mission_items.MAV_FRAME_MISSION and items[-1].x == 0
    land = mission_items.path_to_items(_path(), replace(config, end='land', takeoff=False))
    assert land[-1].command == mission_items.MAV_CMD_NAV_LAND and land[-1].z == 0.0
    assert (land[-1].x, land[-1].y) == (land[-2].x, land[-2].y)
    assert len(land) == 1 + len(mission_items.waypoint_items(land))


def test_ardupilot_starts_with_a_home_placeholder_at_seq_0() -> None:
    config = MissionConfig(ZURICH, hold_time=2.4, acceptance_radius=300.0, autopilot='ardupilot',
                           takeoff=True, simplify=False)
    items = mission_items.path_to_items(_path(), config)
    home = items[0]
    assert home.seq == 0 and home.command == mission_items.MAV_CMD_NAV_WAYPOINT
    assert home.frame == mission_items.MAV_FRAME_GLOBAL_INT and home.z == ZURICH.alt
    assert (home.x, home.y) == (round(ZURICH.lat * 1e7), round(ZURICH.lon * 1e7))
    assert items[1].command == mission_items.MAV_CMD_NAV_TAKEOFF and items[1].seq == 1
    waypoints = mission_items.waypoint_items(items, 'ardupilot')
    assert len(waypoints) == 5
    # As ArduPilot stores them: whole seconds, a byte of radius, no yaw.
    assert {(w.param1, w.param2, w.param4) for w in waypoints} == {(2.0, 255.0, 0.0)}
    back = mission_items.items_to_path(items, ZURICH, 'ardupilot')
    assert np.abs(back - _path()).max() < 0.01


def test_simplify_drops_collinear_points_only() -> None:
    dense = np.column_stack([np.linspace(0, 10, 11), np.zeros(11)])
    path = np.vstack([dense, [[10.0, 5.0], [10.0, 10.0]]])
    kept = mission_items.simplify_path(path, 0.01)
    assert kept.tolist() == [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]
    # A path that doubles back keeps its turning point (distance to the segment, not line).
    back = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 0.0]])
    assert mission_items.simplify_path(back, 0.01).tolist() == back.tolist()
    # Consecutive duplicates go; a single point stays.
    assert len(mission_items.simplify_path([[1.0, 1.0], [1.0, 1.0], [2.0, 2.0]], 0.01)) == 2
    assert mission_items.simplify_path([[1.0, 2.0]], 0.01).tolist() == [[1.0, 2.0]]


def test_simplify_keeps_a_curve_within_tolerance_of_every_point() -> None:
    t = np.linspace(0.0, math.pi, 400)
    arc = np.column_stack([100.0 * np.cos(t), 100.0 * np.sin(t)])
    kept = mission_items.simplify_path(arc, 0.05)
    assert 10 < len(kept) < len(arc)
    segments = np.stack([kept[:-1], kept[1:]], axis=1)
    a, b = segments[:, 0], segments[:, 1]
    ab = b - a
    rel = arc[:, None, :] - a[None]
    tt = np.clip((rel * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    dist = np.linalg.norm(rel - tt[..., None] * ab, axis=-1).min(axis=1)
    assert dist.max() <= 0.05 + 1e-9


def test_simplify_option_in_path_to_items() -> None:
    dense = np.column_stack([np.linspace(0, 10, 11), np.zeros(11)])
    assert len(mission_items.path_to_items(dense, MissionConfig(ZURICH))) == 2
    assert len(mission_items.path_to_items(dense, MissionConfig(ZURICH, simplify=False))) == 11


@pytest.mark.parametrize('kwargs, path, words', [
    ({'autopilot': 'inav'}, _path(), 'autopilot'),
    ({'end': 'loiter'}, _path(), 'end action'),
    ({'altitude': math.nan}, _path(), 'altitude'),
    ({'acceptance_radius': -1.0}, _path(), 'acceptance_radius'),
    ({}, np.zeros((0, 2)), 'non-empty'),
    ({}, [[0.0, math.nan]], 'NaN'),
])
def test_bad_options_and_paths_are_refused(kwargs: dict, path: object, words: str) -> None:
    with pytest.raises(mission_items.MissionConfigError, match=words):
        mission_items.path_to_items(path, MissionConfig(ZURICH, **kwargs))


def test_bad_origin_is_refused() -> None:
    with pytest.raises(mission_items.MissionConfigError, match='latitude'):
        GeoOrigin(91.0, 0.0)
    with pytest.raises(mission_items.MissionConfigError, match='finite'):
        GeoOrigin(math.nan, 0.0)


def test_items_carry_float32_like_the_wire() -> None:
    item = MissionItem(seq=0, command=16, param1=0.1, z=10.123456789)
    assert item.param1 == float(np.float32(0.1)) and item.z == float(np.float32(10.123456789))
    assert MissionItem.from_dict(item.to_dict()) == item
    assert item.to_dict()['param4'] == 0.0
    assert MissionItem.from_dict({**item.to_dict(), 'param4': None}).param4 != 0.0


def test_compare_missions_finds_each_difference() -> None:
    items = mission_items.path_to_items(_path(), MissionConfig(ZURICH, simplify=False))
    assert mission_items.compare_missions(items, list(items)) == []  # NaN yaw equals NaN yaw
    moved = list(items)
    moved[2] = replace(moved[2], x=moved[2].x + 1)
    assert mission_items.compare_missions(items, moved) == [
        f'seq 2: x {items[2].x + 1} != {items[2].x}']
    assert 'count 4 read back, 5 sent' in mission_items.compare_missions(items, items[:4])[0]
    current = [replace(item, current=0) for item in items]
    assert mission_items.compare_missions(items, current) == []  # vehicles rewrite `current`
    many = [replace(item, z=item.z + 1) for item in items]
    assert len(mission_items.compare_missions(items, many, limit=2)) == 3


def test_compare_as_ardupilot_stores_missions() -> None:
    items = mission_items.path_to_items(_path(), MissionConfig(ZURICH, autopilot='ardupilot'))
    stored = [replace(items[0], x=0, y=0, z=0.0)]  # the vehicle's real home at seq 0
    stored += [replace(item, frame=mission_items.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                       z=round(item.z * 100) / 100 + 0.004) for item in items[1:]]
    assert mission_items.compare_missions(items, stored, 'ardupilot') == []
    assert mission_items.compare_missions(items, stored, 'px4') != []
    off = list(stored)
    off[1] = replace(off[1], z=off[1].z + 0.02)
    assert mission_items.compare_missions(items, off, 'ardupilot')[0].startswith('seq 1: z')
