# Baxter (example-robot-data): a box from the table at its front-left to a side table at its right,
# beyond the left arm's reach. Baxter's base frame is at its torso, 0.93 m above the floor, so
# the tables' tops at z = -0.175 stand 0.75 m high. Units: metres; quaternions are (x, y, z, w).
name: baxter_box_handover
robot: {shipped: baxter}
obstacles:
  - name: table
    shape: {type: box, size: [0.60, 1.00, 0.05]}
    pose: {position: [0.80, 0.30, -0.20]}
  - name: side_table
    shape: {type: box, size: [0.50, 0.50, 0.05]}
    pose: {position: [0.25, -0.95, -0.20]}
object:
  name: box
  # Baxter's parallel gripper opens 4.2 cm (two 2.1 cm finger strokes).
  shape: {type: box, size: [0.03, 0.03, 0.15]}
# The box stands upright: its centre is half its height above the table top.
start: {position: [0.70, 0.45, -0.10]}
goal: {position: [0.25, -0.90, -0.10]}
planner: {seed: 0, time_limit: 10.0}
