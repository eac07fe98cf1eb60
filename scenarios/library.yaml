# Shared pieces of the scenarios (report sections 4.1.2-4.1.4).
# The report's figures (4.3, 4.9-4.13) are missing; the geometry below is a
# reconstruction from its text. Units: m, kg, rad. The plane: x right, y up,
# the ground's top face at y = 0. Once chosen, these values stay fixed: the
# benchmark tables depend on them.
environments:
  plain_surface:
    # A long flat table: "slide the load on a table". mu_env = 0.5 is a
    # wooden table under a plastic box.
    shapes:
      - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
  rugged_surface:
    # "Zones of different friction" (section 5.4): a low-friction blue zone,
    # a high-friction red zone in the middle of the way, blue again. The
    # zones are separate abutting shapes so that each contact reads the
    # friction of the zone it touches.
    shapes:
      - {name: blue_zone_left, friction: 0.3, vertices: [[-1.5, -1.0], [2.0, -1.0], [2.0, 0.0], [-1.5, 0.0]]}
      - {name: red_zone, friction: 0.8, vertices: [[2.0, -1.0], [4.0, -1.0], [4.0, 0.0], [2.0, 0.0]]}
      - {name: blue_zone_right, friction: 0.3, vertices: [[4.0, -1.0], [8.0, -1.0], [8.0, 0.0], [4.0, 0.0]]}
  ground_and_central_hill:
    # The ground and a hill in the middle, 0.8 m high and 1.4 m wide at its
    # foot: a square sliding or carried low along the ground runs into it, so
    # the direct way from start to goal is blocked (section 5.2); carried
    # over, the square clears it with its drones 1 m above.
    shapes:
      - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
      - {name: hill, friction: 0.5, vertices: [[2.6, 0.0], [4.0, 0.0], [3.6, 0.8], [3.0, 0.8]]}
  ground_and_central_bump:
    # The ground and a low bump (0.2 m, a fifth of the square's side) in the
    # middle, to pivot the square over (section 5.3).
    shapes:
      - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
      - {name: bump, friction: 0.8, vertices: [[2.0, 0.0], [2.3, 0.0], [2.3, 0.2], [2.0, 0.2]]}
objects:
  square:
    # A 1 m x 1 m homogeneous box of 1 kg; body frame at its centre.
    # mu_obj = 1 so that mu = mu_obj * mu_env equals the surface's value.
    mass: 1.0
    friction: 1.0
    polygons:
      - [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
drone_models:
  standard:
    # A small quadrotor: 0.5 kg, 20 N of thrust (about 4 times its weight),
    # 0.7 rad (40 deg) of tilt, on a 1 m cable. It flies plans at up to
    # 1 m/s and 1 m/s^2 (max_speed, max_acceleration; these are also the
    # defaults of a model without them): slow against its 30 m/s^2 of spare
    # thrust, as the quasi-static waypoints want.
    mass: 0.5
    max_thrust: 20.0
    max_tilt: 0.7
    cable_length: 1.0
    max_speed: 1.0
    max_acceleration: 1.0
