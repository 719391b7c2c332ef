# jackal_lab.yaml: the paper's first hardware experiment, in simulation. A Clearpath Jackal in a
# 7 m x 5 m motion-capture lab drives from (-2.5, 0) to (2.5, 0) around a table; the MPC runs at
# 10 Hz with a 3 s horizon. Failures: 10%, 20% and 30% steering loss (the angular velocity input
# is scaled, as the paper injected them).
name: jackal_lab
description: >-
  Jackal lab run from (-2.5, 0) to (2.5, 0) around a table between two cabinets; failures of
  10%, 20% and 30% steering loss.
dt: 0.1
horizon: 3.0
duration: 45.0
substeps: 10
robot: {radius: 0.3, v_max: 0.6, omega_max: 1.0}
start: [-2.5, 0.0, 0.0]
goal: [2.5, 0.0]
goal_tolerance: 0.2
reference_speed: 0.4
waypoints: [[-1.6, 0.0], [-0.8, 1.0], [0.8, 1.0], [1.6, 0.0]]
workspace: [[-3.5, -2.5], [3.5, -2.5], [3.5, 2.5], [-3.5, 2.5]]
obstacles:
  - name: table
    purpose: blocks the straight line; the route climbs over it, and a robot that turns too little
      on the climb clips its near corner
    polygon: [[-0.7, -1.2], [0.7, -1.2], [0.7, 0.3], [-0.7, 0.3]]
  - name: cabinet north
    purpose: bounds the route above the table; overshooting the top of the climb hits it
    polygon: [[-0.5, 1.75], [0.5, 1.75], [0.5, 2.5], [-0.5, 2.5]]
  - name: bin
    purpose: stands beside the descent towards the goal
    polygon: [[1.9, 0.55], [2.5, 0.55], [2.5, 1.1], [1.9, 1.1]]
failure_onset: 1.0
failures:
  s10: {type: steering_loss, fraction: 0.1}
  s20: {type: steering_loss, fraction: 0.2}
  s30: {type: steering_loss, fraction: 0.3}
controllers:
  c0: {type: pure_pursuit, model: nominal, params: {lookahead: 0.5}}
  c1: {type: pure_pursuit, model: s10, params: {lookahead: 0.5}}
  c2: {type: pure_pursuit, model: s20, params: {lookahead: 0.5}}
  c3: {type: pure_pursuit, model: s30, params: {lookahead: 0.5}}
nominal_controller: c0
noise: {process_xy: 0.005, process_theta: 0.005, measurement_xy: 0.005, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.1, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10}
training: {episodes: 4, start_jitter_xy: 0.05, start_jitter_theta: 0.05}
