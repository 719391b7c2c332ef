# tiny.yaml (fixture of the Python tests): a short corridor with one bend and a pillar, two trained
# failures, a 2 s horizon and 6 s training episodes, so that a model trains in seconds. The wind
# pushes a robot that is not corrected towards the pillar at the bottom of the bend. Two fit and two
# calibration episodes per failure label: enough for plausible sets at miscoverage 0.5 only (at
# 0.05 both `dtmr train` and the loop refuse them; the tests say which).
name: tiny
description: Python test fixture; 10 m with one bend, wind and steering-loss failures.
dt: 0.1
horizon: 2.0
duration: 16.0
substeps: 5
robot: {radius: 0.25, v_max: 1.2, omega_max: 1.0}
start: [0.0, 0.0, 0.0]
goal: [10.0, 0.0]
goal_tolerance: 0.4
reference_speed: 1.0
waypoints: [[3.0, 0.0], [5.0, -1.2], [7.0, -1.2]]
workspace: [[-1.0, -3.0], [11.0, -3.0], [11.0, 2.0], [-1.0, 2.0]]
obstacles:
  - name: pillar
    purpose: below the bend; a robot pushed down by the wind hits it
    polygon: [[4.5, -3.0], [7.5, -3.0], [7.5, -2.2], [4.5, -2.2]]
  - name: block
    purpose: above the bend, forces the route down
    polygon: [[4.0, 0.2], [6.0, 0.2], [6.0, 2.0], [4.0, 2.0]]
failure_onset: 1.0
failures:
  wind: {type: wind, velocity: [0.0, -0.5]}
  steer: {type: steering_loss, fraction: 0.4}
  held_out: {type: steering_loss, fraction: 0.2, train: false}
controllers:
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  cw: {type: mpc, model: wind, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  cs: {type: mpc, model: steer, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
nominal_controller: c0
noise: {process_xy: 0.01, process_theta: 0.005, measurement_xy: 0.01, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.25, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 5, deviation_steps: 5, safety_horizon: 1.0, plausible_alpha: 0.5}
training: {episodes: 2, calibration_episodes: 2, start_jitter_xy: 0.1, start_jitter_theta: 0.05, duration: 6.0, dwell: [1.0, 3.0], onset: [0.0, 3.0]}
