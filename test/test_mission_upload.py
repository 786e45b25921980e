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

"""The mission front door: what a file becomes, and a path uploaded to MAVSDK in one call."""

import json
from pathlib import Path

from igwo_planner.mission import files, items as mission_items
from igwo_planner.mission.files import MissionFileError
from igwo_planner.mission.items import GeoOrigin, MissionConfig, MissionItem
from igwo_planner.mission.protocol import LinkConfig, MissionCancelledError
from igwo_planner.mission.upload import load, OriginRequiredError, upload, upload_path
from mavsdk_autopilot import AutopilotProcess
import numpy as np
import pytest

ORIGIN = GeoOrigin(47.397742, 8.545594, 488.0)
PATH = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 15.0], [-5.0, 30.0]])


def test_a_plan_json_path_is_converted_with_the_mission_options(tmp_path: Path) -> None:
    plan = tmp_path / 'plan.json'
    plan.write_text(json.dumps({'feasible': True, 'path': PATH.tolist()}))
    config = MissionConfig(ORIGIN, takeoff=True, end='rtl', autopilot='ardupilot')
    items, autopilot = load(plan, config)
    assert autopilot == 'ardupilot'
    assert mission_items.compare_missions(
        mission_items.path_to_items(PATH, config), items, autopilot) == []
    with pytest.raises(OriginRequiredError, match='geodetic origin of the map is required'):
        load(plan)


@pytest.mark.parametrize('suffix', ['.plan', '.waypoints'])
def test_a_mission_file_is_taken_as_it_is(tmp_path: Path, suffix: str) -> None:
    sent = mission_items.path_to_items(PATH, MissionConfig(ORIGIN, autopilot='ardupilot'))
    target = tmp_path / f'mission{suffix}'
    files.write_mission(sent, target, autopilot='ardupilot')
    other = MissionConfig(GeoOrigin(0.0, 0.0, 0.0), altitude=99.0)  # ignored for a file
    items, autopilot = load(target, other)
    assert mission_items.compare_missions(sent, items, 'ardupilot') == []
    # A .plan names its firmware; WPL does not, so the default applies unless given.
    assert autopilot == ('ardupilot' if suffix == '.plan' else 'px4')
    assert load(target, autopilot='generic')[1] == 'generic'


@pytest.mark.parametrize('content, words', [
    (None, 'no such file'),
    ('{"feasible": false, "reason": "GOAL_OCCUPIED", "path": []}',
     'no feasible path (GOAL_OCCUPIED)'),
    ('not json', 'not JSON'),
    ('{"path": [[0, 0], [1, NaN]]}', 'NaN or infinite'),
    ('{"path": []}', 'no path'),
])
def test_bad_files_are_one_line_errors(tmp_path: Path, content: str | None,
                                       words: str) -> None:
    target = tmp_path / 'plan.json'
    if content is not None:
        target.write_text(content)
    with pytest.raises(MissionFileError, match=words.replace('(', r'\(').replace(')', r'\)')):
        load(target, MissionConfig(ORIGIN))


def test_upload_path_puts_a_verified_mission_on_the_vehicle() -> None:
    with AutopilotProcess() as autopilot:
        link = LinkConfig(autopilot.connection)
        result = upload_path(PATH, MissionConfig(ORIGIN, simplify=False), link)
        assert result.verified and result.message.startswith('mission of 4 items')
        received = [MissionItem.from_dict(i) for i in autopilot.wait_for_mission(5.0)]
        assert np.abs(mission_items.items_to_path(received, ORIGIN) - PATH).max() < 0.01
        with pytest.raises(MissionCancelledError):
            upload(result.items, link, cancel=lambda: True)
