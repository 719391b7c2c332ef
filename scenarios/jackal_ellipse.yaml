# jackal_ellipse.yaml: the paper's second hardware experiment, in simulation. The Jackal patrols
# an ellipse around the centre of the lab (one lap, anticlockwise, 3 s horizon at 10 Hz).
# Steering loss makes the robot run wide at the ends of the ellipse, where two pillars stand.
name: jackal_ellipse
description: >-
  Jackal patrolling an ellipse (semi-axes 2.0 m x 1.2 m) around a crate at the lab's centre;
  failures of 10%, 20% and 30% steering loss.
dt: 0.1
horizon: 3.0
duration: 60.0
substeps: 10
robot: {radius: 0.3, v_max: 0.6, omega_max: 1.0}
start: [2.0, 0.0, 1.5707963267948966]
reference: {type: ellipse, center: [0.0, 0.0], semi_axes: [2.0, 1.2], period: 40.0, laps: 1}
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
  c0: {type: pure_pursuit, model: nominal, params: {lookahead: 0.5}}
  c1: {type: pure_pursuit, model: s10, params: {lookahead: 0.5}}
  c2: {type: pure_pursuit, model: s20, params: {lookahead: 0.5}}
  c3: {type: pure_pursuit, model: s30, params: {lookahead: 0.5}}
nominal_controller: c0
noise: {process_xy: 0.005, process_theta: 0.005, measurement_xy: 0.005, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.1, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10}
training: {episodes: 4, start_jitter_xy: 0.05, start_jitter_theta: 0.05}
