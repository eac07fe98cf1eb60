# ROS 2 parameters of uav_manip_planner (docs/ros.md).
#   ros2 run uav_manip_planner planner_node --ros-args --params-file config/planner.yaml
#   ros2 run uav_manip_planner scenario_publisher --ros-args --params-file config/planner.yaml
# Every value below is the node's default. A bad value (unknown scenario or
# variant, time_limit <= 0, ...) is refused with the reason, at start-up (the
# node exits with code 1) or by `ros2 param set` (the node keeps the old value).
# Types are strict: a double needs its decimal point (time_limit: 60.0).
# At run time, set `scenario` and `variant` together (one
# set_parameters_atomically request) when the current variant does not exist
# in the new scenario.

uav_manip_planner:
  ros__parameters:
    # Scenario: a name in the installed scenarios/ folder (square_on_surface,
    # square_with_single_drone, square_over_bump, square_over_hill,
    # slide_square_on_rugged_surface) or a path to a scenario YAML.
    scenario: square_on_surface
    # Variant of the scenario (its key under `variants:`); integer or string.
    # Its start, goal and goal radius are the defaults of a request.
    variant: "1"
    # Planner options by name: "report" (the report's algorithm and
    # settings), "default" (with the improvements) or "quasidynamic"
    # (default, plus quasi-dynamic steps where no static forces hold the
    # object; plan contract version 2, docs/decisions.md).
    planner: default
    # Random seed of the planner, >= 0: same scenario, options and seed give
    # the same plan (as `uav-manip-plan` and `api.plan`).
    seed: 0
    # Time limit of the planning of one request, s, > 0.
    time_limit: 60.0
    # Goal radius, m (distance (3.9)), used when a request's `tolerance` is 0;
    # 0..1000 (the bound of a request's tolerance too), where 0 means the
    # scenario variant's goal radius.
    goal_radius: 0.0
    # Frame of every published pose and marker. Requests must use this frame
    # or an empty frame_id.
    frame_id: world
    # Folder for one MCAP log per planned request (created if missing, and
    # proven writable with a probe file when set); "" = no MCAP log.
    record_dir: ""
    # Seconds between the stamps of consecutive waypoints of a path, > 0.
    waypoint_period: 0.1
    # Plan requests that may wait behind the running one, 0..64; more are
    # refused at once (empty plan; ~/status says why and, in retry_after_s,
    # within how many seconds the running plan ends). A request identical to
    # a waiting or running one never counts: it shares that plan.
    max_queued_requests: 4

scenario_publisher:
  ros__parameters:
    # Scenario and variant to publish (same meaning as above).
    scenario: square_on_surface
    variant: "1"
    # Frame of every published message.
    frame_id: world
