# jackal_lab.yaml: the paper's first hardware experiment, in simulation. A Clearpath Jackal in a
# 7 m x 5 m motion-capture lab drives from (-2.5, 0) to (2.5, 0) around a table; the MPC runs at
# 10 Hz with a 3 s horizon. Failures: 10%, 20% and 30% steering loss (the angular velocity input
# is scaled, as the paper injected them). The turn rate is limited to 0.6 rad/s so the climb over
# the table needs most of it; uncorrected steering loss cuts the clearance to the table and
# cabinet (the replanning NMPC compensates part of it, see docs/scenarios.md).
name: jackal_lab
description: >-
  Jackal lab run from (-2.5, 0) to (2.5, 0) around a table between two cabinets; failures of
  10%, 20% and 30% steering loss.
dt: 0.1
horizon: 3.0
duration: 45.0
substeps: 10
robot: {radius: 0.3, v_max: 0.6, omega_max: 0.6}
start: [-2.5, 0.0, 0.0]
goal: [2.5, 0.0]
goal_tolerance: 0.2
reference_speed: 0.5
waypoints: [[-1.6, 0.0], [-0.8, 1.0], [0.8, 1.0], [1.6, 0.0]]
workspace: [[-3.5, -2.5], [3.5, -2.5], [3.5, 2.5], [-3.5, 2.5]]
obstacles:
  - name: table
    purpose: blocks the straight line; the route climbs over it, and a robot that turns too little
      on the climb clips its near corner
    polygon: [[-0.7, -1.2], [0.7, -1.2], [0.7, 0.1], [-0.7, 0.1]]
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
  # One NMPC per failure model (docs/mpc.md). The controllers tuned for a degraded robot keep a
  # wider margin from obstacles than the nominal one, which leaves room for their reachable sets.
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.03}}
  c1: {type: mpc, model: s10, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.2}}
  c2: {type: mpc, model: s20, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.2}}
  c3: {type: mpc, model: s30, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.2}}
  pp: {type: pure_pursuit, model: nominal, params: {lookahead: 0.5}}
nominal_controller: c0
noise: {process_xy: 0.005, process_theta: 0.005, measurement_xy: 0.005, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.1, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10, safety_horizon: 2.0}
training: {episodes: 4, start_jitter_xy: 0.05, start_jitter_theta: 0.05}
