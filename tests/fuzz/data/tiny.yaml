# tiny.yaml: a small, fast scenario for the command-line and fuzz tests (pure-pursuit controllers,
# 10 horizon steps, 80 periods: well under a second per episode; plausible sets at miscoverage 0.25
# so that a quick training's few calibration windows suffice).
name: tiny
dt: 0.1
horizon: 1.0
duration: 8.0
substeps: 4
robot: {radius: 0.2, v_max: 1.0, omega_max: 1.0}
start: [0.0, 0.0, 0.0]
goal: [3.5, 0.0]
goal_tolerance: 0.3
reference_speed: 0.8
waypoints: [[1.5, 0.5]]
workspace: [[-1.0, -2.0], [5.0, -2.0], [5.0, 2.0], [-1.0, 2.0]]
obstacles:
  - name: block
    polygon: [[1.3, -2.0], [1.8, -2.0], [1.8, -0.8], [1.3, -0.8]]
failure_onset: 0.5
failures:
  s30: {type: steering_loss, fraction: 0.3}
  wind: {type: wind, velocity: [0.0, -0.3]}
controllers:
  c0: {type: pure_pursuit, model: nominal, params: {lookahead: 0.5}}
  c1: {type: pure_pursuit, model: s30, params: {lookahead: 0.5}}
  c2: {type: pure_pursuit, model: wind, params: {lookahead: 0.5}}
noise: {process_xy: 0.005, process_theta: 0.005, measurement_xy: 0.005, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.1, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 3, deviation_steps: 5, safety_horizon: 0.5, plausible_alpha: 0.25}
training: {episodes: 2, start_jitter_xy: 0.05, start_jitter_theta: 0.05, dwell: [2.0, 6.0], stop_dwell: [1.0, 3.0]}
