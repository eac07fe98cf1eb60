"""Thin rclpy layer of uav_manip_planner.

- :mod:`uav_manip_planner.ros.conversions`: plane <-> ROS messages (the math is
  :mod:`uav_manip_planner.frames`), and the marker builders.
- :mod:`uav_manip_planner.ros.planner_node`: node ``uav_manip_planner``
  (executable ``planner_node``), the ``~/plan`` services.
- :mod:`uav_manip_planner.ros.scenario_publisher`: node ``scenario_publisher``.
- :mod:`uav_manip_planner.ros.plan_client`: executable ``plan_client``.

Only this subpackage imports rclpy; the planning core does not.
"""
