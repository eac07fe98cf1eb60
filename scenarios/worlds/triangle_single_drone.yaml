# A triangular wedge hung from one drone at its apex, on the library's plain
# table (mu_env 0.5).
#
# Object: an isosceles triangle, base 1.2 m, height 0.9 m, 1 kg (a hollow
# plastic wedge), mu_obj 1.0 so that mu = 0.5 on the table. The body frame
# is at the centroid, one third of the height above the base: vertices
# (-0.6, -0.3), (0.6, -0.3), (0, 0.6); resting on its base the pose is
# y = 0.3.
# Drone: one standard drone (0.5 kg, 20 N, 0.7 rad, 1 m cable) on the apex
# (0, 0.6). The default normal [0, -1] lets its cable pull anywhere in the
# upper half plane of the body frame. The apex is straight above the
# centroid at theta = 0, so clear of the table the wedge hangs in
# equilibrium only level (the one cable must pass through the centre of
# mass): any turned pose in the air is held by no mode. Two variants below
# rely on that to be impossible.
name: triangle_single_drone
environment: plain_surface
object:
  name: wedge
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.6, -0.3], [0.6, -0.3], [0.0, 0.6]]
drones:
  - {name: drone_0, model: standard, attachment: [0.0, 0.6]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  slide:
    description: >
      Move the wedge along the table from x = 0.5 to x = 4.5 resting on its
      base, no rotation: dragged by the apex cable (it pulls up and forward;
      the wide base keeps it from tipping) or lifted level and set down.
    start: [0.5, 0.3, 0.0]
    goal: [4.5, 0.3, 0.0]
  carry:
    description: >
      Lift the wedge from resting at x = 0.5 to hanging level in the air at
      x = 4.0, y = 2.0 (base 1.7 m above the table). theta = 0 is the only
      angle at which the one cable holds it clear of the table.
    start: [0.5, 0.3, 0.0]
    goal: [4.0, 2.0, 0.0]
  turned-in-air:
    expect: refused
    description: >
      Impossible: goal in the air (x = 3.0, y = 2.0) turned by 0.4 rad. With
      one cable on the apex the wedge is held clear of the table only with
      the apex straight above the centroid (theta = 0); every pose within
      the goal radius 0.2 (|theta - 0.4| < 0.2, base at least 1.3 m above
      the table) is held by no mode.
    start: [0.5, 0.3, 0.0]
    goal: [3.0, 2.0, 0.4]
  start-turned-in-air:
    expect: refused
    description: >
      Impossible: the start itself is held by no mode. The wedge starts in
      the air (x = 1.0, y = 2.0) turned by 0.5 rad, touching nothing, so
      the one apex cable cannot balance the moment of its weight; the goal
      (resting on the table at x = 4.0) is an ordinary one.
    start: [1.0, 2.0, 0.5]
    goal: [4.0, 0.3, 0.0]
