# jackal_lab.yaml: the paper's first hardware experiment, in simulation. A Clearpath Jackal in a
# 7 m x 5 m motion-capture lab drives from (-2.5, 0) to (2.5, 0) around a table; the MPC runs at
# 10 Hz with a 3 s horizon. Failures: 10%, 20% and 30% steering loss (the angular velocity input
# is scaled, as the paper injected them).
# The robot runs at 0.8 m/s with the lab's gentle speed ramp (a_max 0.25 m/s^2: braking from
# 0.8 m/s takes 1.3 m) and a turn-rate limit of 0.8 rad/s, so the nominal turn radius at speed is
# 1.0 m. The designed effect: the route runs straight at the table's west face and turns north
# 0.42 m before it (0.12 m beyond the footprint). Uncorrected, a 30% steering loss (s30) leaves
# the robot a turn radius of 1.4 m at speed; the nominal NMPC (c0) believes it can make the bend,
# finds out in the bend, and braking does not stop it before it reaches the table's west face
# (the paper: "without our approach, the robot collides with an obstacle"). The controller that
# knows the loss (c3) slows down before the bend and passes.
name: jackal_lab
description: >-
  Jackal lab run from (-2.5, 0) to (2.5, 0) north around a table between two cabinets; failures
  of 10%, 20% and 30% steering loss.
dt: 0.1
horizon: 3.0
duration: 45.0
substeps: 10
robot: {radius: 0.3, v_max: 1.0, omega_max: 0.8, a_max: 0.25, alpha_max: 1.5}  # lab limits
start: [-2.5, 0.0, 0.0]
goal: [2.5, 0.0]
goal_tolerance: 0.2
reference_speed: 0.8
waypoints: [[-0.5, 0.0], [-0.5, 1.5], [1.5, 1.5], [1.5, 0.0]]
workspace: [[-3.5, -2.5], [3.5, -2.5], [3.5, 2.5], [-3.5, 2.5]]
obstacles:
  - name: table
    purpose: the designed obstacle; the route turns north 0.42 m before its west face, so a robot
      that cannot make the bend at speed (s30 under c0) runs into that face; the route then runs
      along its top (0.42 m above it) and descends 0.42 m past its east face
    polygon: [[-0.08, -1.2], [1.08, -1.2], [1.08, 1.08], [-0.08, 1.08]]
  - name: cabinet east
    purpose: stands 0.75 m east of the descent to the goal; a robot that runs wide out of the bend
      at (1.5, 1.5) heads at it
    polygon: [[2.25, 0.45], [2.9, 0.45], [2.9, 2.5], [2.25, 2.5]]
  - name: cabinet north
    purpose: stands 0.75 m above the top run; a robot that runs wide out of the climb at
      (-0.5, 1.5) heads at it
    polygon: [[-1.5, 2.25], [0.3, 2.25], [0.3, 2.5], [-1.5, 2.5]]
failure_onset: 1.0
failures:
  s10: {type: steering_loss, fraction: 0.1}
  s20: {type: steering_loss, fraction: 0.2}
  s30: {type: steering_loss, fraction: 0.3}
controllers:
  # One NMPC per failure model (docs/mpc.md). The controllers tuned for a degraded robot keep a
  # wider margin from obstacles than the nominal one, which leaves room for their reachable sets.
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.05}}
  c1: {type: mpc, model: s10, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.2}}
  c2: {type: mpc, model: s20, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.2}}
  c3: {type: mpc, model: s30, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.2}}
  pp: {type: pure_pursuit, model: nominal, params: {lookahead: 0.5}}
nominal_controller: c0
noise: {process_xy: 0.005, process_theta: 0.005, measurement_xy: 0.005, measurement_theta: 0.005}
# The backup check (docs/recovery.md): every applied input keeps a stop checked to rest. With the
# horizon check, 4 of 60 audited episodes collided after a plan from which no stop was safe; with
# the backup check none, and 59 reached the goal (benchmarks/RESULTS.md, "The safety check").
# detection_confirm 2: the monitor's alarm rises or ends only after two clean windows in a row
# agree; the plausible sets are not delayed (docs/recovery.md; benchmarks/RESULTS.md, "The
# monitor's detection").
# held_sets 2: while the evidence spans a switch the set is the union of the last two clean
# windows' sets; with one, the held sets missed the true failure 2.3x as often as the clean ones
# (kNN), with two 0.1x, outcomes unchanged (benchmarks/RESULTS.md, "The loop's own windows").
# The models of the RESULTS are `dtmr train` followed by `dtmr calibrate --episodes 400 --rounds 3`.
recovery: {gamma: 0.75, eta_star: 0.1, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10, safety_horizon: 2.0, safety_check: backup, detection_confirm: 2, held_sets: 2}
# Training: segments outlast the 3 s horizon and each episode favours one controller (focus), so
# that every controller-failure pair has plans realised over the whole horizon for its joint tube.
training: {episodes: 20, calibration_episodes: 200, start_jitter_xy: 0.05, start_jitter_theta: 0.05, dwell: [3.5, 7.0], stop_dwell: [3.5, 5.0], stop_probability: 0.1, focus: 0.5}
