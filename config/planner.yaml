# Defaults of the igwo_planner node (`ros2 run igwo_planner planner --ros-args
# --params-file .../config/planner.yaml`). These equal the values the node declares, so the
# file documents them and is the one place to change them for a deployment.
# `/**/igwo_planner` matches the node in any namespace.
/**/igwo_planner:
  ros__parameters:
    algorithm: igwo             # igwo, gwo, pso or woa
    agents: 40                  # search agents (wolves); the paper uses 40
    iterations: 200             # optimizer iterations per plan (at most: stall_iterations)
    waypoints: 20               # waypoints the optimizer places (the paper's m = 20)
    objective: default          # 'default' or the paper's Eq. (11) 'paper'
    penalty: 10.0               # penalty per obstacle crossing (P = 10 in the paper)
    cost_weight: 0.0            # w of J = integral of (1 + w v/100) ds; 0 = shortest path
    unknown_cost: 0.0           # value v of unknown cells in J (unknown_is_occupied false)
    seed: -1                    # -1 = a fresh random seed per plan
    seed_neighbours: 32         # seed grid search: 8-, 16- or 32-connected
    seed_tighten: 20            # elastic-band passes onto obstacle corners; 0 = off
    seed_refine: 4              # seed search splits cells k x k on small maps; 1 = off
    stall_iterations: 40        # stop after this many iterations without gain; 0 = all
    occupied_threshold: 65      # occupancy >= this is an obstacle (map_server's 0.65)
    unknown_is_occupied: true   # unknown (-1) cells are obstacles
    inflation_radius: 0.2       # m, obstacles grown by the UAV's radius + margin
    max_planning_time: 5.0      # s per plan; 0 = no limit
    path_resolution: 0.0        # m, densify the published path; 0 = off
    replan_on_map_update: false # re-plan the current goal when a new map arrives
    use_odom_start: false       # start from `odom` instead of the TF pose / start_pose
    global_frame: ''            # frame of the plans (Nav2's global_frame); '' = the map's frame_id
    robot_base_frame: base_link # its TF pose in global_frame is the start when none is sent
    transform_tolerance: 0.3    # s a TF lookup waits; an older robot pose is TF_ERROR
    progress_period: 0.1        # s between plan_progress messages; 0 = every improvement
    planner_ids: [GridBased]    # planner_id values the Nav2 actions accept (Nav2's default BT sends GridBased)
    managed: false              # true: a lifecycle node for nav2_lifecycle_manager (start-up only)
