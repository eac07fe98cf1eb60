# Report section 5.1, figure 4.9: two drones and a square on a plain table.
# Drones hang from the square's two top corners. The cable of an attachment
# can pull anywhere in the half plane above the top face (normal [0, -1]
# into the object, equation (3.18)).
name: square_on_surface
environment: plain_surface
object: square
drones:
  - {name: drone_0, model: standard, attachment: [-0.5, 0.5]}
  - {name: drone_1, model: standard, attachment: [0.5, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  "1":
    description: >
      Translate the square along the table: start resting on the table at
      x = 0.5, goal resting at x = 4.5, no rotation. The report's planner
      lifts it over instead of sliding it (figure 5.1).
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]
  "2":
    description: >
      Tip the square over onto its right face (a quarter turn clockwise,
      -pi/2) and move on: from resting at x = 0.5 to resting at x = 2.5.
      Free motion: the report's planner never reaches it (closest 0.275).
    start: [0.5, 0.5, 0.0]
    goal: [2.5, 0.5, -1.5707963267948966]
  "2-on-surface":
    description: >
      Variant 2 with the motion restricted to the surface (section 5.1.2,
      figure 5.3). Decision: "stays attached to the surface" is read as "the
      object as a whole never leaves the surface": every node touches the
      environment and every mode keeps at least one environment contact
      non-separate. Forbidding "separate" on every contact would make the
      rotation impossible: from a flat face both corners would keep v_y = 0,
      hence omega = 0 (see docs/decisions.md, tested).
    start: [0.5, 0.5, 0.0]
    goal: [2.5, 0.5, -1.5707963267948966]
    require_contact: true
  "3":
    description: >
      A goal in the air with a rotation (section 5.1.3): from resting at
      x = 0.5 to x = 3.0, y = 2.0, turned by 0.5 rad. With both cables at
      the top corners the tilted square is statically held by two strained
      cables for |theta| < pi/4.
    start: [0.5, 0.5, 0.0]
    goal: [3.0, 2.0, 0.5]
