# A small, fast scenario for the recovery tests: a 12 m corridor with one bend past a post, a wind
# that pushes the robot towards the south wall, and a 30% steering loss. Short horizon (2 s) and
# few controllers keep training in seconds.
name: corridor
dt: 0.1
horizon: 2.0
duration: 25.0
substeps: 5
robot: {radius: 0.25, v_max: 1.0, omega_max: 1.0, a_max: 1.5, alpha_max: 3.0}
start: [0.0, 0.0, 0.0]
goal: [12.0, 1.0]
goal_tolerance: 0.4
reference_speed: 0.8
waypoints: [[5.0, 0.0], [7.0, 1.0]]
workspace: [[-1.0, -2.0], [13.5, -2.0], [13.5, 3.0], [-1.0, 3.0]]
obstacles:
  - name: post
    purpose: inside the bend; a robot that turns too early or is pushed south clips it
    polygon: [[6.0, -0.9], [6.8, -0.9], [6.8, -0.3], [6.0, -0.3]]
failure_onset: 1.5
failures:
  wind: {type: wind, velocity: [0.0, -0.3]}
  s30: {type: steering_loss, fraction: 0.3}
controllers:
  c0: {type: mpc, model: nominal, backend: sqp, params: {safety_margin: 0.05}}
  cw: {type: mpc, model: wind, backend: sqp, params: {safety_margin: 0.15}}
  cs: {type: mpc, model: s30, backend: sqp, params: {safety_margin: 0.15}}
nominal_controller: c0
noise: {process_xy: 0.01, process_theta: 0.005, measurement_xy: 0.01, measurement_theta: 0.005}
recovery: {eta_star: 0.2, neighbors: 5, safety_horizon: 1.5}
training: {episodes: 6, calibration_episodes: 60, dwell: [1.5, 4.0], stop_probability: 0.2, onset: [0.0, 8.0]}
