# Defaults of the mission_bridge node (`ros2 run igwo_planner mission_bridge --ros-args
# --params-file .../config/mission_bridge.yaml`). They equal the values the node declares;
# origin_lat / origin_lon have no usable default on purpose: set them for your site (the
# geodetic position of the map frame's origin), or every upload is refused.
# `/**/mission_bridge` matches the node in any namespace.
/**/mission_bridge:
  ros__parameters:
    connection: udpin:0.0.0.0:14550  # pymavlink: udpin:/udpout:HOST:PORT, tcp:HOST:PORT, /dev/ttyUSB0
    baud: 57600                 # serial links only
    source_system: 255          # our MAVLink ids (255/190: a ground station's mission planner)
    source_component: 190
    target_system: 1            # the vehicle
    target_component: 1         # its autopilot; 0 = any component of target_system
    map_frame: map              # a plan in any other frame_id is refused
    origin_lat: .nan            # WGS84 degrees of the map origin (required)
    origin_lon: .nan            # WGS84 degrees of the map origin (required)
    origin_alt: 0.0             # m, height of the map origin (geodesy, ArduPilot home item)
    altitude: 10.0              # m above home (MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    acceptance_radius: 0.0      # m, NAV_WAYPOINT param2; 0: to each waypoint (PX4: its default)
    hold_time: 0.0              # s, NAV_WAYPOINT param1
    takeoff: false              # NAV_TAKEOFF at the first point first
    takeoff_altitude: 0.0       # m above home; 0 = altitude
    end_action: none            # none, rtl (NAV_RETURN_TO_LAUNCH) or land (NAV_LAND at the end)
    autopilot: px4              # px4, generic, or ardupilot (seq 0 = home placeholder)
    simplify: true              # drop collinear interior waypoints
    simplify_tolerance: 0.01    # m
    verify: true                # read the mission back and compare item by item
    auto_upload: false          # upload each new plan without a service call
    timeout: 1.5                # s, mission protocol default timeout (MAVLink spec)
    item_timeout: 0.25          # s, mission item timeout (MAVLink spec)
    retries: 5                  # resends without progress before giving up (MAVLink spec)
    attempts: 3                 # whole-transfer restarts when the vehicle abandons one
    adaptive_timeouts: true     # first resend after the measured round-trip timeout
    heartbeat_timeout: 5.0      # s
    signing_key: ''             # MAVLink 2 signing, 64 hex digits; '' = off
    accept_unsigned: false      # with a key: also accept unsigned / wrongly signed messages
    diagnostics_period: 1.0     # s
    origin_source: parameters   # parameters, gps_global_origin (EKF origin) or home_position (asked of the vehicle)
    fence_on_upload: false      # send the fence of the latest map before each mission
    fence_max_vertices: 64      # fence items the autopilot stores (PX4 64, ArduPilot 70)
    fence_inclusion: free_space # inclusion polygon: free_space (around the plan's start) or extent
    fence_margin: 0.0           # m a fence polygon may grow beyond an obstacle; 0 = inflation / 2
    occupied_threshold: 65      # the planner's grid settings, repeated for the fence
    unknown_is_occupied: true
    inflation_radius: 0.2       # m
    vehicle_frame: base_link    # TF child frame of the vehicle (the planner's robot_base_frame)
    publish_vehicle_tf: true    # TF map_frame -> vehicle_frame from GLOBAL_POSITION_INT
    telemetry_timeout: 1.0      # s without a valid position: stale, no TF
    telemetry_rate: 10.0        # Hz of GLOBAL_POSITION_INT asked of a silent vehicle; 0 = never
    max_vehicle_speed: 60.0     # m/s: a faster jump is a glitch, ignored
    max_start_distance: 5.0     # m: a path starting further from the vehicle is refused
    replan_on_map_change: false # replace a route a new map blocks
    pause_on_no_path: true      # DO_PAUSE_CONTINUE 0 when no replacement exists, 1 when found
    replan_timeout: 10.0        # s: an unanswered replan counts as no path
