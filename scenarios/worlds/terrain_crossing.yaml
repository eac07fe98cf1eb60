# A box dragged across a long rugged terrain of 22 convex shapes, by two
# drones: once always touching the terrain, once free.
#
# Terrain (x = -1.5..9.5, each shape its own friction):
# - five abutting ground slabs 0.5 m thick with top at y = 0, mu_env 0.5,
#   0.7, 0.4, 0.6, 0.5 (dirt, gravel, wet clay, grass, dirt);
# - low bumps and pebbles (trapezoids and triangles 0.03-0.08 m high, a
#   tenth of the box or less, mu_env 0.8: stones) on the ground, on the
#   plateau and on the top step;
# - a slope up (0.2 m over 0.6 m, 18 deg) to a plateau 0.8 m long, and a
#   slope down (0.2 m over 0.6 m) off it;
# - two steps (0.12 m each, mu_env 0.7: concrete): a sheer step at x = 5.8
#   and a second one at x = 6.6 with a short ramp (0.12 m over 0.3 m) up to
#   it; the goal is on the top step, 0.24 m above the ground, between two
#   bumps.
# Shapes touch only along edges (bumps sit on slabs, the plateau abuts
# both slopes, the ramp abuts the top step).
# Object: a box 0.6 m x 0.6 m of 1.0 kg, mu_obj 1.0, body frame at its
# centre. Every feature is lower than half the box, so it can be dragged
# over each with one edge or corner on the ground while the cables carry
# most of the weight (a contact of any small force keeps "touching").
# Drones: two standard drones on the top corners (+-0.3, 0.3), 0.6 m apart.
name: terrain_crossing
environment:
  name: rugged_terrain
  shapes:
    - {name: ground_0, friction: 0.5, vertices: [[-1.5, -0.5], [1.0, -0.5], [1.0, 0.0], [-1.5, 0.0]]}
    - {name: ground_1, friction: 0.7, vertices: [[1.0, -0.5], [3.0, -0.5], [3.0, 0.0], [1.0, 0.0]]}
    - {name: ground_2, friction: 0.4, vertices: [[3.0, -0.5], [5.0, -0.5], [5.0, 0.0], [3.0, 0.0]]}
    - {name: ground_3, friction: 0.6, vertices: [[5.0, -0.5], [7.0, -0.5], [7.0, 0.0], [5.0, 0.0]]}
    - {name: ground_4, friction: 0.5, vertices: [[7.0, -0.5], [9.5, -0.5], [9.5, 0.0], [7.0, 0.0]]}
    - {name: pebble_0, friction: 0.8, vertices: [[0.6, 0.0], [0.8, 0.0], [0.7, 0.04]]}
    - {name: bump_0, friction: 0.8, vertices: [[1.2, 0.0], [1.5, 0.0], [1.425, 0.06], [1.275, 0.06]]}
    - {name: bump_1, friction: 0.8, vertices: [[1.9, 0.0], [2.1, 0.0], [2.05, 0.05], [1.95, 0.05]]}
    - {name: bump_2, friction: 0.8, vertices: [[2.4, 0.0], [2.8, 0.0], [2.7, 0.08], [2.5, 0.08]]}
    - {name: pebble_1, friction: 0.8, vertices: [[3.0, 0.0], [3.1, 0.0], [3.05, 0.03]]}
    - {name: slope_up, friction: 0.6, vertices: [[3.2, 0.0], [3.8, 0.0], [3.8, 0.2]]}
    - {name: plateau, friction: 0.6, vertices: [[3.8, 0.0], [4.6, 0.0], [4.6, 0.2], [3.8, 0.2]]}
    - {name: plateau_bump, friction: 0.8, vertices: [[4.0, 0.2], [4.2, 0.2], [4.15, 0.25], [4.05, 0.25]]}
    - {name: plateau_pebble, friction: 0.8, vertices: [[4.35, 0.2], [4.45, 0.2], [4.4, 0.24]]}
    - {name: slope_down, friction: 0.6, vertices: [[4.6, 0.0], [5.2, 0.0], [4.6, 0.2]]}
    - {name: bump_3, friction: 0.8, vertices: [[5.3, 0.0], [5.5, 0.0], [5.45, 0.05], [5.35, 0.05]]}
    - {name: step_1, friction: 0.7, vertices: [[5.8, 0.0], [9.5, 0.0], [9.5, 0.12], [5.8, 0.12]]}
    - {name: ramp, friction: 0.7, vertices: [[6.3, 0.12], [6.6, 0.12], [6.6, 0.24]]}
    - {name: step_2, friction: 0.7, vertices: [[6.6, 0.12], [9.5, 0.12], [9.5, 0.24], [6.6, 0.24]]}
    - {name: step_bump_0, friction: 0.8, vertices: [[7.0, 0.24], [7.2, 0.24], [7.15, 0.28], [7.05, 0.28]]}
    - {name: step_pebble, friction: 0.8, vertices: [[7.5, 0.24], [7.6, 0.24], [7.55, 0.28]]}
    - {name: step_bump_1, friction: 0.8, vertices: [[8.6, 0.24], [8.9, 0.24], [8.825, 0.29], [8.675, 0.29]]}
object:
  name: box
  mass: 1.0
  friction: 1.0
  polygons:
    - [[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.3, 0.3]}
  - {name: drone_1, model: standard, attachment: [0.3, 0.3]}
bounds: {x: [-1.0, 9.0], y: [0.0, 4.0]}
variants:
  keep-contact:
    description: >
      Cross the whole terrain always touching it (require_contact): from
      resting on the ground at x = 0.0 to resting on the top step at
      x = 8.0 (y = 0.54), over the pebbles and bumps, up and down the
      plateau's slopes and up both steps: slid, tipped and dragged with an
      edge on the ground.
    start: [0.0, 0.3, 0.0]
    goal: [8.0, 0.54, 0.0]
    require_contact: true
  free:
    description: >
      The same crossing with free motion: the box may be lifted over the
      terrain (carried level or turned) or dragged, whichever the planner
      finds.
    start: [0.0, 0.3, 0.0]
    goal: [8.0, 0.54, 0.0]
