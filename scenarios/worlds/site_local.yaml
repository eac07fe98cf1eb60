# One corner of a site: the task of site_map (the same four shapes, the
# same square and drones, the same bounds and variant) without the other
# 252 shapes of the map. The pair measures what a world of many shapes
# costs a plan that meets only a few of them: site_map's median against
# this one's, in one benchmark run.
#
# Environment: a ground (mu_env 0.5) from x = -1.5 to 8.0, a low bump
# (0.12 m, mu_env 0.6) at x = 2.2..2.8 on the way, a rock (0.3 m,
# mu_env 0.7) at x = 5.6..6.2 beyond the goal and a shelf (mu_env 0.5) at
# the top left corner of the bounds (y = 3.8..4.0, x = -1.5..0.0).
# Object and drones: the library's square (1 m, 1 kg, mu_obj 1) and two
# standard drones on its top corners, as in square_on_surface.
name: site_local
environment:
  name: site_corner
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: bump, friction: 0.6, vertices: [[2.2, 0.0], [2.8, 0.0], [2.7, 0.12], [2.3, 0.12]]}
    - {name: rock, friction: 0.7, vertices: [[5.6, 0.0], [6.2, 0.0], [6.0, 0.3], [5.8, 0.3]]}
    - {name: shelf, friction: 0.5, vertices: [[-1.5, 3.8], [0.0, 3.8], [0.0, 4.0], [-1.5, 4.0]]}
object: square
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.5]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  across:
    description: >
      Move the square from resting at x = 0.5 to resting at x = 4.5, past
      the bump: slid over it, pivoted on it or lifted.
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]
