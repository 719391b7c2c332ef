# jackal_ellipse.yaml: the paper's second hardware experiment, in simulation. The Jackal patrols
# an ellipse around the centre of the lab (one lap in 22 s, anticlockwise, 3 s horizon at 10 Hz).
# The ends of the ellipse need most of the turn rate (omega_max 0.6 rad/s at 0.57 m/s), so an
# uncorrected 30% steering loss runs wide there: its path error is about 3x the matched
# controller's (the paper: "without correction the robot diverges from its task"). Pillars stand
# just outside both ends.
name: jackal_ellipse
description: >-
  Jackal patrolling an ellipse (semi-axes 2.0 m x 1.2 m, 22 s a lap) around a crate at the lab's centre;
  failures of 10%, 20% and 30% steering loss.
dt: 0.1
horizon: 3.0
duration: 40.0
substeps: 10
robot: {radius: 0.3, v_max: 0.6, omega_max: 0.6}
start: [2.0, 0.0, 1.5707963267948966]
reference: {type: ellipse, center: [0.0, 0.0], semi_axes: [2.0, 1.2], period: 22.0, laps: 1}
workspace: [[-3.5, -2.5], [3.5, -2.5], [3.5, 2.5], [-3.5, 2.5]]
obstacles:
  - name: crate
    purpose: the patrolled object at the centre; cutting inside the ellipse hits it
    polygon: [[-0.6, -0.35], [0.6, -0.35], [0.6, 0.35], [-0.6, 0.35]]
  - name: pillar east
    purpose: just outside the east end of the ellipse; running wide there hits it
    polygon: [[2.6, -0.3], [3.0, -0.3], [3.0, 0.3], [2.6, 0.3]]
  - name: pillar west
    purpose: just outside the west end of the ellipse
    polygon: [[-3.0, -0.3], [-2.6, -0.3], [-2.6, 0.3], [-3.0, 0.3]]
  - name: shelf north
    purpose: outside the top of the ellipse, against the north wall
    polygon: [[-0.8, 1.85], [0.8, 1.85], [0.8, 2.5], [-0.8, 2.5]]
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
