# An L-shaped bracket (non-convex: the union of two rectangles) moved by two
# drones on the library's plain table (mu_env 0.5).
#
# Object: a foot 1.0 m long and 0.3 m thick and a leg 0.3 m wide rising to
# 1.0 m on its left end, 1.2 kg (a welded steel-tube bracket), mu_obj 1.0.
# Body frame at the outer (bottom-left) corner, so lying on its foot the
# pose is y = 0; the centre of mass is (0.356, 0.356), over the foot.
# Turned a quarter counter-clockwise about that corner (theta = pi/2) the
# bracket lies on the leg's outer face and the foot's end stands up: both
# faces are then at y = 0 (the leg from x - 1.0 to x - 0.3, the foot's side
# from x - 0.3 to x).
# Drones: two standard drones, one on the leg's top (0.15, 1.0) and one on
# the foot's top face near its end (0.85, 0.3); 0.86 m apart, and the foot
# drone's cable hangs 0.55 m to the right of the leg.
name: ell_bracket
environment: plain_surface
object:
  name: ell
  mass: 1.2
  friction: 1.0
  polygons:
    - [[0.0, 0.0], [1.0, 0.0], [1.0, 0.3], [0.0, 0.3]]
    - [[0.0, 0.3], [0.3, 0.3], [0.3, 1.0], [0.0, 1.0]]
drones:
  - {name: drone_0, model: standard, attachment: [0.15, 1.0]}
  - {name: drone_1, model: standard, attachment: [0.85, 0.3]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  slide:
    description: >
      Drag the bracket along the table on its foot from x = 0.5 to x = 4.0,
      no rotation.
    start: [0.5, 0.0, 0.0]
    goal: [4.0, 0.0, 0.0]
  tip-over:
    description: >
      Tip the bracket backwards a quarter turn (theta +pi/2) about its
      bottom-left corner onto the leg: from lying on the foot at x = 1.5
      to lying on the leg at the same corner x = 1.5 (a pure pivot lands
      exactly there; the cables hold the load back once the centre of mass
      passes over the corner).
    start: [1.5, 0.0, 0.0]
    goal: [1.5, 0.0, 1.5707963267948966]
  carry:
    description: >
      Lift the bracket off the table and hang it in the air: from lying at
      x = 0.5 to x = 4.0, y = 1.5 turned by 0.2 rad (two cables at
      different heights hold it turned).
    start: [0.5, 0.0, 0.0]
    goal: [4.0, 1.5, 0.2]
