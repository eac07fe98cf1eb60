# A heavy box slid and carried by four drones at 90% of their total thrust.
#
# Drones: four standard drones (0.5 kg, 20 N, 0.7 rad, 1 m cables): 80 N of
# thrust in all. Object: a box 1.2 m wide, 0.5 m tall, of 5.33945 kg (a
# crate of tiles), so that object and drones weigh
# (5.33945 + 4 x 0.5) x 9.81 = 72.0 N = 0.9 x 80 N: held in the air every
# drone gives 18 N on average, 2 N below its limit, and little is left to
# tilt (a drone at 20 N carrying its 18 N share can tilt at most
# acos(18/20) = 0.45 rad). mu_obj 1.0 on the library's plain table
# (mu = 0.5); body frame at the centre, resting y = 0.25.
# Attachments on the top face at x = -0.6, -0.2, 0.2, 0.6 (0.4 m apart,
# drone bodies of 0.1 m radius hang apart).
name: heavy_box_four_drones
environment: plain_surface
object:
  name: heavy_crate
  mass: 5.33945
  friction: 1.0
  polygons:
    - [[-0.6, -0.25], [0.6, -0.25], [0.6, 0.25], [-0.6, 0.25]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.6, 0.25]}
  - {name: drone_1, model: standard, attachment: [-0.2, 0.25]}
  - {name: drone_2, model: standard, attachment: [0.2, 0.25]}
  - {name: drone_3, model: standard, attachment: [0.6, 0.25]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  slide:
    description: >
      Drag the heavy box along the table from x = 0.5 to x = 4.5 resting on
      its bottom (the table carries most of the weight; the drones pull
      forward against mu = 0.5).
    start: [0.5, 0.25, 0.0]
    goal: [4.5, 0.25, 0.0]
  carry:
    description: >
      Lift the heavy box off the table into the air at 90% of the total
      thrust: from resting at x = 0.5 to held level at x = 4.0, y = 1.5.
    start: [0.5, 0.25, 0.0]
    goal: [4.0, 1.5, 0.0]
