# jackal_ellipse.yaml: the paper's second hardware experiment, in simulation. The Jackal (the
# same limits as jackal_lab.yaml) patrols an ellipse around a crate at the centre of the lab:
# anticlockwise, one lap in 23 s (0.51 m/s mean), 3 s horizon at 10 Hz. There is no goal: the
# patrol lasts `duration` (three laps and a bit) and summary.json reports the path error of every
# completed lap (`lap_path_errors`).
# The designed effect: the ends of the ellipse (curvature 0.98 1/m) need about 0.5 rad/s of turn
# rate at the patrol speed. With a 30% steering loss (s30) the robot has 0.56 rad/s left, so a
# controller that knows the loss (c3) can still follow the ellipse at speed, commanding 1/0.7 of
# the turn rate; the nominal NMPC (c0) believes every command turns the robot fully and keeps
# planning on that belief: it under-steers at both ends of every lap and runs wide, a cross-track
# error of about 10x nominal after the first lap (benchmarks/RESULTS.md). The error settles at
# that level rather than growing without bound: the progress-indexed reference
# (sim/reference_clock.hpp) waits for the robot, so it never falls behind lap after lap.
# The turn-rate weight r_omega (0.25) penalises the command's distance from the reference's
# feed-forward turn rate, which is the nominal robot's; a controller for a steering loss must
# command more than that, so a heavier weight would bias every controller but c0.
# The obstacles stand 0.6 m or more from the route: they bound the patrol, they do not make it.
name: jackal_ellipse
description: >-
  Jackal patrolling an ellipse (semi-axes 2.2 m x 1.5 m, 23 s a lap, no goal: three laps in the
  75 s) around a crate at the lab's centre; failures of 10%, 20% and 30% steering loss.
dt: 0.1
horizon: 3.0
duration: 75.0
substeps: 10
robot: {radius: 0.3, v_max: 1.0, omega_max: 0.8, a_max: 0.25, alpha_max: 1.5}
start: [2.2, 0.0, 1.5707963267948966]  # the east end, heading north
reference: {type: ellipse, center: [0.0, 0.0], semi_axes: [2.2, 1.5], period: 23.0}
workspace: [[-3.5, -2.5], [3.5, -2.5], [3.5, 2.5], [-3.5, 2.5]]
obstacles:
  - name: crate
    purpose: the patrolled object at the centre; cutting inside the ellipse hits it
    polygon: [[-0.6, -0.35], [0.6, -0.35], [0.6, 0.35], [-0.6, 0.35]]
  - name: pillar east
    purpose: 0.7 m outside the east end of the ellipse, where a robot that runs wide goes
    polygon: [[2.9, -0.3], [3.3, -0.3], [3.3, 0.3], [2.9, 0.3]]
  - name: pillar west
    purpose: 0.7 m outside the west end of the ellipse
    polygon: [[-3.3, -0.3], [-2.9, -0.3], [-2.9, 0.3], [-3.3, 0.3]]
  - name: shelf north
    purpose: 0.6 m above the top of the ellipse, against the north wall
    polygon: [[-0.8, 2.1], [0.8, 2.1], [0.8, 2.5], [-0.8, 2.5]]
failure_onset: 1.0
failures:
  s10: {type: steering_loss, fraction: 0.1}
  s20: {type: steering_loss, fraction: 0.2}
  s30: {type: steering_loss, fraction: 0.3}
controllers:
  # One NMPC per failure model (docs/mpc.md). No obstacle is within reach of the route, so the
  # obstacle margins do not bind here.
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.25, safety_margin: 0.03}}
  c1: {type: mpc, model: s10, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.25, safety_margin: 0.2}}
  c2: {type: mpc, model: s20, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.25, safety_margin: 0.2}}
  c3: {type: mpc, model: s30, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.25, safety_margin: 0.2}}
  pp: {type: pure_pursuit, model: nominal, params: {lookahead: 0.5}}
nominal_controller: c0
noise: {process_xy: 0.005, process_theta: 0.005, measurement_xy: 0.005, measurement_theta: 0.005}
# eta_star: auto, the model's matched eta* (0.021 m with seed 1; docs/recovery.md): with the
# fixed 0.1 every controller met eta* on the nominal robot, c3 (30% loss) in 97% of the windows,
# and the full policy kept c3 on the nominal robot with 8x the path error; with auto it converges
# to the nominal controller (1.01x after two laps) and still corrects the losses
# (benchmarks/RESULTS.md, "jackal_ellipse").
# held_sets 2: while the evidence spans a switch the set is the union of the last two clean
# windows' sets; with one, the held sets missed the true failure 2.0x as often as the clean ones
# (boundary), with two 0.3x, the decisions otherwise unchanged (benchmarks/RESULTS.md, "The loop's
# own windows"). The models of the RESULTS are `dtmr train` followed by
# `dtmr calibrate --episodes 400 --rounds 3`.
recovery: {gamma: 0.75, eta_star: auto, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10, safety_horizon: 2.0, held_sets: 2}
# Training: segments outlast the 3 s horizon and each episode favours one controller (focus), so
# that every controller-failure pair has plans realised over the whole horizon for its joint tube.
# boundary_support_share 0.05: the boundary scheme measures to the leaves where a loss is >= 5% of
# the training samples; with the tree's decision leaves alone s30 was missed beyond its level
# (0.058) with larger sets (benchmarks/RESULTS.md, "Support regions").
training: {episodes: 20, calibration_episodes: 200, start_jitter_xy: 0.05, start_jitter_theta: 0.05, dwell: [3.5, 7.0], stop_dwell: [3.5, 5.0], stop_probability: 0.1, focus: 0.5, boundary_support_share: 0.05}
