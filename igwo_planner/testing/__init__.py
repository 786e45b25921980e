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

"""
The test harness: vehicles, links, node processes and probes for tests, benches and the demo.

Imported by name (``from igwo_planner.testing.autopilot import AutopilotProcess``) from
test/, bench/ and demo/; nothing in the planner itself imports it. Each module keeps its
heavy imports (mavsdk, rclpy, pymavlink) to itself, so importing one part costs only that
part. Every child process it starts dies with the process that started it
(:mod:`igwo_planner.testing.processes`), so a killed test run leaves no node or autopilot
behind to answer the next run.
"""
