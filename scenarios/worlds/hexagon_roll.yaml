# A hexagonal drum rolled along the ground by two drones, and over a low
# bump.
#
# Object: a regular hexagon of circumradius 0.5 m (side 0.5 m, apothem
# 0.433 m), 1.5 kg (a hollow wooden drum), mu_obj 1.0. Body frame at the
# centre; a flat face down, so resting on the ground the pose is
# y = 0.433. A sixth of a turn clockwise (theta -pi/3) rolls it onto its
# next face and moves the centre 0.5 m (one side) to the right.
# Drones: two standard drones on the two vertices of the top face,
# (-0.25, 0.433) and (0.25, 0.433), 0.5 m apart; their cables pull in the
# half plane outward of that face, which turns with the drum.
# Environment: a ground of mu_env 0.6 (rubber mat; mu = 0.6, enough for the
# pivot vertex not to slip while the cables pull sideways) and a bump
# 0.12 m high and 0.3 m wide (a quarter of the drum's height) at
# x = 2.6..2.9, mu_env 0.8.
name: hexagon_roll
environment:
  name: ground_and_low_bump
  shapes:
    - {name: ground, friction: 0.6, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: bump, friction: 0.8, vertices: [[2.6, 0.0], [2.9, 0.0], [2.9, 0.12], [2.6, 0.12]]}
object:
  name: hexagon
  mass: 1.5
  friction: 1.0
  polygons:
    - [[0.5, 0.0], [0.25, 0.4330127], [-0.25, 0.4330127], [-0.5, 0.0], [-0.25, -0.4330127], [0.25, -0.4330127]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.25, 0.4330127]}
  - {name: drone_1, model: standard, attachment: [0.25, 0.4330127]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  roll-one:
    description: >
      Roll the drum one face to the right keeping it on the ground: from
      resting at x = 0.5 to resting at x = 1.0 turned -pi/3 (a pure pivot
      about the right bottom vertex lands exactly there).
    start: [0.5, 0.4330127, 0.0]
    goal: [1.0, 0.4330127, -1.0471975511965976]
    require_contact: true
  roll-two:
    description: >
      Roll the drum two faces to the right on the ground: from x = 0.5 to
      x = 1.5 turned -2 pi/3, two pivots (or pivots and slides) in a row.
    start: [0.5, 0.4330127, 0.0]
    goal: [1.5, 0.4330127, -2.0943951023931953]
    require_contact: true
  over-bump:
    description: >
      From resting left of the bump (x = 1.5) to resting right of it
      (x = 4.0) turned -pi/3, always touching the ground or the bump
      (rolled or slid up and over it, or pivoted on it).
    start: [1.5, 0.4330127, 0.0]
    goal: [4.0, 0.4330127, -1.0471975511965976]
    require_contact: true
  lifted-on-contact:
    expect: refused
    description: >
      Impossible: the goal is in the air (x = 3.0, y = 2.0, the drum 1.57 m
      above the ground) but the variant requires contact (every pose must
      touch the environment). No pose within the goal radius 0.2 touches
      anything, so no allowed mode holds the goal.
    start: [1.5, 0.4330127, 0.0]
    goal: [3.0, 2.0, 0.0]
    require_contact: true
