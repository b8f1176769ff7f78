# The paper's Fig. 1: a bottle carried from a table at the robot's front-left
# to a utility cart at its right. Units: metres; quaternions are (x, y, z, w).
name: fig1_bottle_to_cart
robot: {shipped: dual_lwa4d}
obstacles:
  - name: table
    shape: {type: box, size: [0.70, 1.00, 0.72]}
    pose: {position: [0.75, 0.45, 0.36]}
  - name: cart
    shape: {type: box, size: [0.50, 0.40, 0.60]}
    pose: {position: [0.15, -0.80, 0.30]}
object:
  name: bottle
  shape: {type: cylinder, radius: 0.035, length: 0.28}
# The bottle stands upright: its centre is half its length above the surface.
start: {position: [0.55, 0.50, 0.86]}
goal: {position: [0.15, -0.70, 0.74]}
planner: {seed: 0, time_limit: 10.0}
