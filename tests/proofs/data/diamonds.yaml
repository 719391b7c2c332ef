# diamonds.yaml (tests): paper_sim with diamond obstacles beside the route, so that safe
# certificates need separating lines (axis-aligned blocks are nearly all decided by bounding
# boxes). Certified with the square footprint and axes tubes (the legacy kind).
name: diamonds
description: >-
  paper_sim with diamond obstacles beside the route (test corpus).
dt: 0.1
horizon: 5.0          # MPC horizon [s] (N = 50 steps), as in the paper
duration: 60.0
substeps: 10          # RK4 sub-steps of the plant per control period
robot: {radius: 0.3, v_max: 1.5, omega_max: 1.0}
start: [0.0, 0.0, 0.0]
goal: [25.0, 0.0]
goal_tolerance: 0.4
reference_speed: 1.0
waypoints: [[5.0, 0.0], [8.0, -2.5], [12.0, -2.5], [15.0, 2.5], [19.0, 2.5], [22.0, 0.0]]
workspace: [[-2.0, -5.0], [27.0, -5.0], [27.0, 5.0], [-2.0, 5.0]]
obstacles:
  - {name: d1, purpose: a diamond beside the first straight, polygon: [[3.0, 1.1], [3.9, 2.0], [3.0, 2.9], [2.1, 2.0]]}
  - {name: d2, purpose: a diamond above the first bend, polygon: [[10.0, -1.6], [11.0, -0.6], [10.0, 0.4], [9.0, -0.6]]}
  - {name: d3, purpose: a diamond below the climb, polygon: [[16.5, -2.5], [17.5, -1.5], [16.5, -0.5], [15.5, -1.5]]}
  - {name: d4, purpose: a diamond above the last straight, polygon: [[20.5, 3.3], [21.3, 4.1], [20.5, 4.9], [19.7, 4.1]]}
  - {name: tri, purpose: a triangle under the first bend, polygon: [[6.0, -4.5], [8.0, -4.5], [7.0, -3.6]]}
failure_onset: 2.0
failures:
  f1: {type: speed_steering_loss, gain: 0.6}     # omega_e = omega (1 - 0.6 v)
  f2: {type: steering_loss, fraction: 0.3}
  f4: {type: wind, velocity: [0.0, -0.45]}
controllers:
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.05}}
  c1: {type: mpc, model: f1, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.3}}
  c2: {type: mpc, model: f2, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.3}}
  c4: {type: mpc, model: f4, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.3}}
  pp: {type: pure_pursuit, model: nominal}
nominal_controller: c0
noise: {process_xy: 0.01, process_theta: 0.005, measurement_xy: 0.01, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.25, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10, safety_horizon: 2.5}
training: {episodes: 2, start_jitter_xy: 0.1, start_jitter_theta: 0.05, duration: 20.0}
