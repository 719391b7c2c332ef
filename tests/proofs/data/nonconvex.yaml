# nonconvex.yaml (tests): a non-convex map that is certified end to end. The workspace has a
# bite out of its top wall at x in [12.5, 14] (a notch down to y = 4) and the upper block is an
# L (two convex parts): the certificates carry the workspace hull split into free parts and a
# wall part, and the L's convex partition, which the checker verifies exactly.
name: nonconvex
description: >-
  paper_sim with a notched workspace and an L-shaped obstacle (test corpus).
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
workspace: [[-2.0, -5.0], [27.0, -5.0], [27.0, 5.0], [14.0, 5.0], [14.0, 4.0], [12.5, 4.0], [12.5, 5.0], [-2.0, 5.0]]
obstacles:
  - name: upper ell
    purpose: an L hanging from the top wall; its foot reaches towards the first bend (non-convex)
    polygon: [[7.5, -1.0], [11.5, -1.0], [11.5, 1.0], [9.5, 1.0], [9.5, 5.0], [7.5, 5.0]]
  - name: lower block
    purpose: rises from the bottom wall; a robot that runs wide out of the climb hits its face
    polygon: [[15.5, -5.0], [19.5, -5.0], [19.5, 1.2], [15.5, 1.2]]
  - name: pillar
    purpose: narrows the bottom of the first bend
    polygon: [[8.5, -5.0], [11.5, -5.0], [11.5, -3.2], [8.5, -3.2]]
failure_onset: 2.0
failures:
  f2: {type: steering_loss, fraction: 0.3}
  f4: {type: wind, velocity: [0.0, -0.45]}
controllers:
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.05}}
  c2: {type: mpc, model: f2, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.3}}
  c4: {type: mpc, model: f4, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.3}}
  pp: {type: pure_pursuit, model: nominal}
nominal_controller: c0
noise: {process_xy: 0.01, process_theta: 0.005, measurement_xy: 0.01, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.25, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10, safety_horizon: 2.5}
training: {episodes: 2, start_jitter_xy: 0.1, start_jitter_theta: 0.05, duration: 20.0}
