# PR2 (example-robot-data, torso lift at 0.2 m): a box from the table at its front-left to a side
# table at its right, beyond the left arm's reach. Units: metres; quaternions are (x, y, z, w).
name: pr2_box_handover
robot: {shipped: pr2}
obstacles:
  - name: table
    shape: {type: box, size: [0.60, 1.00, 0.05]}
    pose: {position: [0.85, 0.30, 0.70]}
  - name: side_table
    shape: {type: box, size: [0.50, 0.50, 0.05]}
    pose: {position: [0.20, -0.95, 0.70]}
object:
  name: box
  shape: {type: box, size: [0.05, 0.05, 0.15]}
start: {position: [0.62, 0.60, 0.80]}
goal: {position: [0.20, -0.85, 0.80]}
# PR2's links are big meshes: the exact checks of a handover take it 15–25 s on a 2-core machine.
planner: {seed: 0, time_limit: 30.0}
