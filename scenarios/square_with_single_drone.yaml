# Report section 5.5, figure 4.13: one drone hangs the square from the
# middle of its top face. Lifted clear of the table, the square is then in
# static equilibrium only at theta = 0 (the cable must pass through the
# centre of mass), which is what the report's variants 4 and 5 turn on.
name: square_with_single_drone
environment: plain_surface
object: square
drones:
  - {name: drone_0, model: standard, attachment: [0.0, 0.5]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  "1":
    description: >
      Move the square along the table from x = 0.5 to x = 4.5 (section
      5.5.1): dragged (right-slide) or lifted (separate).
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, 0.0]
  "2":
    description: >
      Tip the square a quarter turn clockwise onto its right face, pivoting
      on the table (section 5.5.2), and drag it a little on: from resting at
      x = 0.5 to resting at x = 1.75, theta = -pi/2. A pure pivot lands at
      x = 1.5; once tipped, the cable hangs from the square's right face and
      can only pull to the right, so a goal beyond the landing point is the
      reachable one.
    start: [0.5, 0.5, 0.0]
    goal: [1.75, 0.5, -1.5707963267948966]
  "3":
    description: >
      Tip the square over and slide it far (section 5.5.3): goal resting at
      x = 4.5, theta = -pi/2. The report's fixed increments explore the
      table but never match the rotation (closest 1.669).
    start: [0.5, 0.5, 0.0]
    goal: [4.5, 0.5, -1.5707963267948966]
  "4":
    description: >
      Carry the square through the air (section 5.5.4): from held at
      x = 0.5, y = 2.0 to x = 4.5, y = 2.5, both with theta exactly 0, the
      only angle at which one cable holds it clear of the table. Every
      sampled pose with another angle is invalid, so only the goal samples
      move the object: the report's tree is its path (30 nodes).
    start: [0.5, 2.0, 0.0]
    goal: [4.5, 2.5, 0.0]
  "5":
    description: >
      Variants 4 and 2 combined (section 5.5.5): the square starts held in
      the air as in variant 4 (x = 1.0, y = 2.5, theta = 0) and must end tipped onto its
      right face on the table (x = 4.5, theta = -pi/2); distance 5.60 (the
      report's closest is 5.565). Every sampled motion turns the square,
      and quasi-statically one cable cannot hold it turned in the air.
    start: [1.0, 2.5, 0.0]
    goal: [4.5, 0.5, -1.5707963267948966]
