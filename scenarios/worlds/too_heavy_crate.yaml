# A crate too heavy for its two drones to lift, which they can still drag.
#
# Object: a crate 1.2 m wide and 0.4 m tall of 8 kg (a tool chest: heavier
# than the few kg of the other worlds on purpose), mu_obj 0.5 (plastic
# skids; mu = 0.25 on the library's plain table), body frame at its
# centre, resting y = 0.2.
# Drones: two standard drones on the top face at x = -0.5 and 0.5. Their
# 2 x 20 N of thrust less their own 2 x 4.9 N leave at most 30.2 N of
# cable pull, against a weight of 78.5 N: the crate cannot leave the
# table. Dragging it can work: at 20 N and 0.7 rad of tilt each drone
# pulls 12.9 N forward and 10.4 N up, so the table carries 57.7 N and
# friction resists 0.25 x 57.7 = 14.4 N < 25.8 N. One equilibrium of the
# slide (both bottom corners right-slide): each cable pulls (8.31, 6.0) N,
# so each drone's thrust is (8.31, 10.9) N, 13.7 N at a tilt of 0.65 rad;
# the corners carry 27.7 N (left) and 38.8 N (right), friction
# 0.25 x 66.5 = 16.6 N balancing the 2 x 8.31 N of pull, and the moments
# about the centre cancel.
name: too_heavy_crate
environment: plain_surface
object:
  name: tool_chest
  mass: 8.0
  friction: 0.5
  polygons:
    - [[-0.6, -0.2], [0.6, -0.2], [0.6, 0.2], [-0.6, 0.2]]
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.2]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.2]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  drag:
    description: >
      Drag the crate along the table from x = 0.5 to x = 3.0: possible, the
      drones pull it forward with tilted thrust while the table carries
      most of its weight.
    start: [0.5, 0.2, 0.0]
    goal: [3.0, 0.2, 0.0]
  lift:
    expect: refused
    description: >
      Impossible, too heavy: the goal is in the air (x = 3.0, y = 1.5, the
      crate's bottom 1.3 m above the table), where the cables alone would
      have to carry 78.5 N and can give at most 30.2 N.
    start: [0.5, 0.2, 0.0]
    goal: [3.0, 1.5, 0.0]
