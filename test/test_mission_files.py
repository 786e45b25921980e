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

"""QGC WPL 110 and QGroundControl .plan files: round trips, interop with mavwp, bad files."""

import json
from pathlib import Path
import subprocess

from conftest import executable
from igwo_planner.fence import build_fence
from igwo_planner.grid import Grid
from igwo_planner.mission import files, items as mission_items
from igwo_planner.mission.fence_items import (
    fence_to_polygons, FencePolygon, polygon_items, polygons as fence_polygons)
from igwo_planner.mission.items import GeoOrigin, MissionConfig, MissionItem
import numpy as np
from pymavlink import mavwp
import pytest

ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
PATH = np.array([[0.0, 0.0], [12.3456, 0.0], [20.0, 7.77], [3.3, 15.0]])


def _items(autopilot: str = 'px4') -> list[MissionItem]:
    config = MissionConfig(ORIGIN, altitude=12.3, acceptance_radius=0.7, hold_time=1.1,
                           takeoff=True, end='land', autopilot=autopilot, simplify=False)
    return mission_items.path_to_items(PATH, config)


def _same(a: list[MissionItem], b: list[MissionItem]) -> bool:
    """Return whether two item lists are equal field by field, NaN equal to NaN."""
    return len(a) == len(b) and not mission_items.compare_missions(a, b) and all(
        x.current == y.current for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize('autopilot', ['px4', 'ardupilot', 'generic'])
def test_wpl_round_trip_gives_the_same_items(tmp_path: Path, autopilot: str) -> None:
    items = _items(autopilot)
    target = tmp_path / 'mission.waypoints'
    files.write_wpl(items, target)
    assert target.read_text().startswith('QGC WPL 110\n')
    back = files.read_wpl(target)
    assert _same(items, back)
    assert [(i.x, i.y, i.frame) for i in back] == [(i.x, i.y, i.frame) for i in items]


def test_wpl_uses_float_degree_frames_that_mavwp_reads(tmp_path: Path) -> None:
    items = _items()
    target = tmp_path / 'mission.txt'
    files.write_wpl(items, target)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(target)) == len(items)
    first = loader.wp(1)
    assert first.frame == mission_items.MAV_FRAME_GLOBAL_RELATIVE_ALT  # 3, degrees as floats
    assert first.x == pytest.approx(items[1].x / 1e7, abs=1e-9)
    assert first.z == pytest.approx(12.3, abs=1e-5)


def test_a_file_mavwp_saved_reads_back_within_its_precision(tmp_path: Path) -> None:
    items = _items()
    loader = mavwp.MAVWPLoader()
    for item in items:
        frame, x, y = files._to_file_xy(item)
        loader.add(mavwp.mavutil.mavlink.MAVLink_mission_item_message(
            0, 0, item.seq, frame, item.command, item.current, item.autocontinue,
            item.param1, item.param2, item.param3, item.param4, x, y, item.z))
    target = tmp_path / 'saved.waypoints'
    loader.save(str(target))  # %f: 6 decimals, ~11 cm of latitude
    back = files.read_wpl(target)
    assert [i.command for i in back] == [i.command for i in items]
    assert max(abs(a.x - b.x) for a, b in zip(items, back, strict=True)) <= 5
    assert not _same(items, back)  # why write_wpl does not use MAVWPLoader.save


def test_mission_planner_style_file(tmp_path: Path) -> None:
    text = ('QGC WPL 110\n'
            '0\t1\t0\t16\t0\t0\t0\t0\t-35.363262\t149.165237\t584.09\t1\n'
            '# the first waypoint\n'
            '1\t0\t3\t22\t0.000000\t0.000000\t0.000000\t0.000000\t0\t0\t20\t1\n'
            '2\t0\t3\t16\t0\t0\t0\t0\t-35.3632\t149.1652\t20.5\t1\n'
            '3\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1\n')
    target = tmp_path / 'mp.waypoints'
    target.write_text(text)
    items = files.read_wpl(target)
    assert [i.command for i in items] == [16, 22, 16, 20]
    assert items[0].frame == mission_items.MAV_FRAME_GLOBAL_INT
    assert (items[0].x, items[0].y) == (-353632620, 1491652370)
    assert items[2].frame == mission_items.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT and items[2].z == 20.5
    # mavwp numbers items in file order, whatever the seq column says.
    target.write_text(text.replace('\n2\t0\t3', '\n7\t0\t3'))
    assert [i.seq for i in files.read_wpl(target)] == [0, 1, 2, 3]


@pytest.mark.parametrize('autopilot', ['px4', 'ardupilot'])
def test_plan_round_trip_gives_the_same_items(tmp_path: Path, autopilot: str) -> None:
    items = _items(autopilot)
    target = tmp_path / 'mission.plan'
    files.write_plan(items, target, autopilot=autopilot)
    back, found = files.read_plan(target)
    assert found == autopilot
    assert _same(items, back)


def test_plan_is_what_qgroundcontrol_writes(tmp_path: Path) -> None:
    px4 = tmp_path / 'px4.plan'
    files.write_plan(_items('px4'), px4, autopilot='px4')
    document = json.loads(px4.read_text())
    assert document['fileType'] == 'Plan' and document['version'] == 1
    mission = document['mission']
    assert mission['version'] == 2 and mission['firmwareType'] == 12
    assert len(mission['items']) == len(_items('px4'))
    takeoff = mission['items'][0]
    assert takeoff['type'] == 'SimpleItem' and takeoff['command'] == 22
    assert takeoff['frame'] == 3 and takeoff['params'][3] is None  # NaN yaw is null
    assert takeoff['params'][4] == pytest.approx(ORIGIN.lat, abs=1e-7)
    assert [i['doJumpId'] for i in mission['items']] == list(range(1, len(mission['items']) + 1))
    ardu = tmp_path / 'ardu.plan'
    files.write_plan(_items('ardupilot'), ardu, autopilot='ardupilot')
    mission = json.loads(ardu.read_text())['mission']
    assert mission['firmwareType'] == 3
    assert len(mission['items']) == len(_items('ardupilot')) - 1  # home is not an item
    assert mission['plannedHomePosition'] == pytest.approx([ORIGIN.lat, ORIGIN.lon, ORIGIN.alt])


def test_read_mission_detects_the_format(tmp_path: Path) -> None:
    items = _items()
    wpl, plan = tmp_path / 'a.dat', tmp_path / 'b.dat'
    files.write_wpl(items, wpl)
    files.write_plan(items, plan)
    assert _same(files.read_mission(wpl)[0], items)
    assert _same(files.read_mission(plan)[0], items)
    assert files.write_mission(items, tmp_path / 'c.plan') == 'plan'
    with pytest.raises(files.MissionFileError, match='cannot tell the format'):
        files.write_mission(items, tmp_path / 'c.unknown')


@pytest.mark.parametrize('name, text, words', [
    ('bad.waypoints', 'QGC WPL 999\n', 'not a QGC WPL 110 file'),
    ('short.waypoints', 'QGC WPL 110\n0\t1\t0\t16\n', 'not a QGC WPL 110 file'),
    ('bad.plan', '{"fileType": "Plan", "mission": {"items": [{"type": "ComplexItem"}]}}',
     'ComplexItem'),
    ('broken.plan', '{"fileType": ', 'not JSON'),
    ('other.plan', '{"fileType": "Fence"}', 'fileType'),
    ('params.plan', '{"fileType": "Plan", "mission": {"items": [{"type": "SimpleItem", '
     '"command": 16, "frame": 3, "params": [0, 0, "x", 0, 1, 2, 3]}]}}', 'not a number'),
])
def test_bad_files_raise_one_clear_error(tmp_path: Path, name: str, text: str,
                                         words: str) -> None:
    target = tmp_path / name
    target.write_text(text)
    with pytest.raises(files.MissionFileError, match=words):
        files.read_mission(target)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(files.MissionFileError, match='cannot read'):
        files.read_wpl(tmp_path / 'nope.waypoints')
    with pytest.raises(files.MissionFileError, match='cannot read'):
        files.read_plan(tmp_path / 'nope.plan')


def test_igwo_mission_export_writes_what_an_upload_would_send(tmp_path: Path) -> None:
    plan = tmp_path / 'plan.json'
    plan.write_text(json.dumps({'feasible': True, 'path': PATH.tolist()}))
    origin = [str(v) for v in (ORIGIN.lat, ORIGIN.lon, ORIGIN.alt)]
    for fmt, name in (('wpl', 'out.waypoints'), ('plan', 'out.plan')):
        out = tmp_path / name
        done = subprocess.run(
            [executable('igwo-mission'), 'export', '--path', str(plan), '--format', fmt,
             '--out', str(out), '--origin', *origin, '--altitude', '12.3', '--takeoff',
             '--land', '--hold', '1.1', '--acceptance-radius', '0.7', '--no-simplify'],
            capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        assert _same(files.read_mission(out)[0], _items())
    done = subprocess.run([executable('igwo-mission'), 'export', '--path', str(plan),
                           '--format', 'wpl', '--out', str(tmp_path / 'x')],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and '--origin LAT LON ALT is required' in done.stderr


def _fence_polygons() -> list[FencePolygon]:
    mask = np.zeros((60, 80), dtype=bool)
    mask[10:20, 10:30] = mask[40:55, 50:52] = True
    fence = build_fence(Grid.from_mask(mask, 0.1, -3.0, -2.0, inflation_radius=0.4),
                        start=(-2.9, -1.9))
    return fence_to_polygons(fence, ORIGIN)


def test_plan_geofence_round_trip_is_exact_and_qgroundcontrol_shaped(tmp_path: Path) -> None:
    polygons = _fence_polygons()
    path = tmp_path / 'both.plan'
    files.write_plan(_items(), path, fence=polygons)
    assert files.read_plan_fence(path) == polygons
    assert mission_items.compare_missions(_items(), files.read_plan(path)[0]) == []
    section = json.loads(path.read_text())['geoFence']
    assert section['version'] == 2 and section['circles'] == []
    first = section['polygons'][0]
    assert first['inclusion'] is True and first['version'] == 1
    assert first['polygon'][0] == [polygons[0].vertices[0][0] / 1e7,
                                   polygons[0].vertices[0][1] / 1e7]
    assert [p['inclusion'] for p in section['polygons']].count(False) == len(polygons) - 1
    # Items <-> polygons: one item per vertex, param1 = the polygon's vertex count.
    items = polygon_items(polygons)
    assert len(items) == sum(len(p.vertices) for p in polygons)
    assert all(i.mission_type == mission_items.MAV_MISSION_TYPE_FENCE for i in items)
    assert {i.command for i in items} == {5001, 5002}
    assert fence_polygons(items) == polygons


def test_fence_items_that_are_not_whole_polygons_are_refused() -> None:
    items = polygon_items(_fence_polygons())
    with pytest.raises(mission_items.MissionConfigError, match='not one polygon of 4'):
        fence_polygons(items[:3])
    with pytest.raises(mission_items.MissionConfigError, match='only polygon vertices'):
        fence_polygons(_items())


def test_plan_without_fence_reads_no_polygons_and_bad_fences_are_one_line(
        tmp_path: Path) -> None:
    path = tmp_path / 'm.plan'
    files.write_plan(_items(), path)
    assert files.read_plan_fence(path) == []
    document = json.loads(path.read_text())
    document['geoFence']['polygons'] = [{'inclusion': False, 'polygon': [[1, 2], [3, 4]]}]
    path.write_text(json.dumps(document))
    with pytest.raises(files.MissionFileError, match='fence polygon 1 has 2 vertices'):
        files.read_plan_fence(path)
