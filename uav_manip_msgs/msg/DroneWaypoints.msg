# What one drone does at each waypoint of a plan (index k = waypoint k of the
# paths of the same answer). World frame of the answer's paths, z up.

uint8 CABLE_STRAINED=1  # the cable is taut and pulls the object toward the drone
uint8 CABLE_LOOSE=2     # the cable carries no force; the drone is within its length

# Thrust of the drone at waypoint k, N: cable force plus the drone's weight
# (report (3.15)), the plane's (x, y) as the frame's (x, z); y is 0.
geometry_msgs/Vector3[] thrusts
# Cable mode of the motion from waypoint k to k + 1: CABLE_STRAINED or CABLE_LOOSE.
uint8[] cable_modes
