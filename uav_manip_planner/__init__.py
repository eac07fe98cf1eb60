"""uav_manip_planner: contact-mode-guided planning for cable-suspended manipulation.

The core (everything outside ``uav_manip_planner.ros``) needs no ROS.
"""

__version__ = "0.1.0"
