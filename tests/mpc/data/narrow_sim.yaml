# narrow_sim.yaml (test fixture of tests/mpc): paper_sim.yaml with the workspace narrowed to
# y in [-3.6, 3.1] (the blocks and the pillar follow the walls), so that running wide out of a bend
# is fatal: the nominal NMPC hits the pillar under the f4 wind, the wind-matched one does not.
# Derived from paper_sim.yaml of the mpc branch; paper_sim.yaml itself is unchanged.
#
# A cluttered corridor: the reference weaves through a chicane of blocks attached to the walls.
# The turns need most of the robot's turn rate, so a robot whose steering is degraded and is
# not corrected runs wide out of a turn and into a block or a wall (the paper's red path).
name: narrow_sim
description: >-
  Cluttered corridor, 25 m from (0,0) to (25,0) through a chicane; five trained failures
  (f1 speed-dependent steering loss, f2 30% steering loss, f3 icy spin, f4 wind bias, f5 10%
  steering loss) and an untrained `unknown` 20% steering loss between f2 and f5.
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
workspace: [[-2.0, -3.6], [27.0, -3.6], [27.0, 3.1], [-2.0, 3.1]]
obstacles:
  - name: upper block
    purpose: hangs from the top wall and forces the route down into the first bend
    polygon: [[7.0, -1.0], [12.5, -1.0], [12.5, 3.1], [7.0, 3.1]]
  - name: lower block
    purpose: rises from the bottom wall; a robot that runs wide out of the climb hits its face
    polygon: [[15.0, -3.6], [19.5, -3.6], [19.5, 1.3], [15.0, 1.3]]
  - name: pillar
    purpose: narrows the exit of the first bend at the bottom wall
    polygon: [[9.0, -3.6], [11.0, -3.6], [11.0, -3.0], [9.0, -3.0]]
  - name: goal post
    purpose: a post just before the goal on the upper side
    polygon: [[22.5, 1.6], [23.5, 1.6], [23.5, 2.6], [22.5, 2.6]]
failure_onset: 2.0
failures:
  f1: {type: speed_steering_loss, gain: 0.5}     # omega_e = omega (1 - 0.5 v)
  f2: {type: steering_loss, fraction: 0.3}
  f3: {type: ice, spin_rate: -0.15, traction: 0.85}
  f4: {type: wind, velocity: [0.0, -0.3]}
  f5: {type: steering_loss, fraction: 0.1}
  unknown: {type: steering_loss, fraction: 0.2, train: false}
controllers:
  # One NMPC per failure model (docs/mpc.md); params map 1:1 to mpc::TrackingOptions/SqpOptions.
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  c1: {type: mpc, model: f1, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  c2: {type: mpc, model: f2, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  c3: {type: mpc, model: f3, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  c4: {type: mpc, model: f4, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  c5: {type: mpc, model: f5, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5}}
  pp: {type: pure_pursuit, model: nominal}
nominal_controller: c0
noise: {process_xy: 0.01, process_theta: 0.005, measurement_xy: 0.01, measurement_theta: 0.005}
recovery: {gamma: 0.75, eta_star: 0.25, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10}
training: {episodes: 4, start_jitter_xy: 0.1, start_jitter_theta: 0.05}
