# paper_sim.yaml: the simulation case study of Peddi & Bezzo (start (0,0), goal (25,0)).
#
# A corridor of right-angle bends: the route descends into a lower passage under the upper block,
# climbs through a narrow gap between the upper and the lower block, runs along the top and drops
# back to the goal. The robot is heavy (a_max 0.4 m/s^2: braking from the reference speed
# 1.2 m/s takes 1.8 m) and the bends need most of its turn rate at that speed (nominal turn
# radius 1.2 m). The designed effect (the paper's story is f1):
# - f1 (speed-dependent steering loss, omega_e = omega (1 - 0.6 v): 28% of the steering left at
#   1.2 m/s, 70% at 0.5 m/s). The nominal NMPC c0 believes it can take the bends at speed; it
#   finds out too late, runs wide out of the descent at (6,-3) and, braking, hits the ledge (the
#   paper's red path; in a few seeds already the upper block's west face in the first bend). c5
#   (tuned for f5, 10% loss: the tree's early confusion) slows a little for the descent, but runs
#   wide out of the bend at (12,-3) into the lower block's west face (the magenta path). c1
#   knows that slowing down restores steering: it brakes before each bend and passes (the blue
#   path); its margin is derived for every steering failure with at least its
#   own steering (nominal, f5, f2, f1), so it is the controller safe for the whole plausible set.
# - unknown (20% loss, untrained, between f5 and f2) and f2 (30%): the same bend; the nominal
#   robot runs wide into the ledge. f5 (10%) is mild enough for c0 to pass, and c2 (tuned for
#   30%) already slows down enough to pass under f1.
# - f4 (wind pushing south at 0.45 m/s) drives the uncorrected robot into the ledge as well; c4
#   leans into the wind. f3 (icy spin) the nominal NMPC absorbs; c3 counters it too.
# Obstacle margins (safety_margin) are each controller's own, not one uniform number: the largest
# across-track deviation of its plans over the safety horizon under every failure it is meant for
# (scripts/derive_margins.py; its rule is in its header). Derived with `--seeds 6 --start 0.05
# --iterate 2` on this map at reference speed 1.0 m/s with a 2 m gap and the ledge 7 cm lower,
# not re-derived on the final map (benchmarks/RESULTS.md).
name: paper_sim
description: >-
  Corridor of right-angle bends, 25 m from (0,0) to (25,0); five trained failures (f1
  speed-dependent steering loss, f2 30% steering loss, f3 icy spin, f4 wind bias, f5 10%
  steering loss) and an untrained `unknown` 20% steering loss between f2 and f5.
dt: 0.1
horizon: 5.0          # MPC horizon [s] (N = 50 steps), as in the paper
duration: 60.0
substeps: 10          # RK4 sub-steps of the plant per control period
robot: {radius: 0.3, v_max: 1.5, omega_max: 1.0, a_max: 0.4, alpha_max: 2.0}  # a heavy platform
start: [0.0, 0.0, 0.0]
goal: [25.0, 0.0]
goal_tolerance: 0.4
reference_speed: 1.2   # the bends need omega = 1 = omega_max at this speed
waypoints: [[6.0, 0.0], [6.0, -3.0], [12.0, -3.0], [12.0, 3.0], [19.0, 3.0], [19.0, 0.0]]
workspace: [[-2.0, -5.0], [27.0, -5.0], [27.0, 5.0], [-2.0, 5.0]]
obstacles:
  - name: upper block
    purpose: hangs from the top wall; the route descends along its west face (x = 7, 0.7 m from
      the route's centre line) and runs under it; a robot that runs wide out of the first bend
      at (6,0) comes close to that face
    polygon: [[7.0, -1.8], [11.1, -1.8], [11.1, 5.0], [7.0, 5.0]]
  - name: lower block
    purpose: rises from the bottom wall; with the upper block it leaves a 1.6 m gap for the
      climb (x = 11.1 .. 12.7; the route at x = 12 leaves 0.6 m and 0.4 m beside the robot, room
      for c4's 0.45 m margin); running wide out of the bend at (12,-3)
      heads straight at its west face (f1 under c5)
    polygon: [[12.7, -5.0], [18.0, -5.0], [18.0, 1.8], [12.7, 1.8]]
  - name: ledge
    purpose: the designed obstacle; it stands 0.48 m below the lower passage at the bend (6,-3),
      so the nominal robot passes it with 0.07 m to spare while a robot that cannot turn at speed
      (f1, f2, unknown under c0) or is pushed south (f4 under c0) runs wide out of the descent
      into it
    polygon: [[4.5, -5.0], [8.0, -5.0], [8.0, -3.48], [4.5, -3.48]]
  - name: post
    purpose: hangs from the top wall beyond the top run; a robot that runs wide out of the bend at
      (19,3) meets it
    polygon: [[20.0, 1.0], [21.0, 1.0], [21.0, 5.0], [20.0, 5.0]]
failure_onset: 2.0
failures:
  f1: {type: speed_steering_loss, gain: 0.6}     # omega_e = omega (1 - 0.6 v)
  f2: {type: steering_loss, fraction: 0.3}
  f3: {type: ice, spin_rate: -0.3, traction: 0.8}
  f4: {type: wind, velocity: [0.0, -0.45]}
  f5: {type: steering_loss, fraction: 0.1}
  unknown: {type: steering_loss, fraction: 0.2, train: false}
controllers:
  # One NMPC per failure model (docs/mpc.md); params map 1:1 to mpc::TrackingOptions/SqpOptions.
  c0: {type: mpc, model: nominal, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.06}}
  c1: {type: mpc, model: f1, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.28}}
  c2: {type: mpc, model: f2, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.19}}
  c3: {type: mpc, model: f3, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.09}}
  c4: {type: mpc, model: f4, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.45}}
  c5: {type: mpc, model: f5, backend: sqp, params: {q_pos: 10, q_theta: 1, r_v: 1, r_omega: 0.5, safety_margin: 0.08}}
  pp: {type: pure_pursuit, model: nominal}
nominal_controller: c0
noise: {process_xy: 0.01, process_theta: 0.005, measurement_xy: 0.01, measurement_theta: 0.005}
# The backup check (docs/recovery.md): a driving plan answers for its first period, the stop from
# where that leads for the rest. The horizon check left the robot stopped at the first bend in
# every episode (no plan has its whole 2.5 s tube clear of the wall there); the backup check
# reaches the goal (benchmarks/RESULTS.md, "The safety check"). Under the wind f4 neither does:
# while the wind is plausible rest is no fixed point, so the stop is no fail-safe and no backup,
# and with no hold in the library nothing is; the loop logs no_safe_action and applies the plan
# proven clear the longest, of c4 (the wind's controller) once the tree has detected the wind
# (benchmarks/RESULTS.md, "Rest under a drift", "The wind at the goal").
# detection_confirm 2: the monitor's alarm rises or ends only after two clean windows in a row
# agree; the plausible sets are not delayed (docs/recovery.md; benchmarks/RESULTS.md, "The
# monitor's detection").
# held_sets: the boundary scheme holds the union of the last two clean windows' sets while the
# evidence spans a switch, kNN the last one. On a model calibrated on the loop's windows the
# boundary's held sets missed the true failure 2.8x as often as the clean ones with one set and
# 0.7x with two, goals unchanged (200-seed campaign: >= 0.98 under every failure but f3 and f4,
# f3 stuck 0.52 -> 0.42); kNN's fell from 2.0x to 0.3x too, but its goals did not hold (f2 0.99
# -> 0.94, f1 0.98 -> 0.96), so kNN keeps one (benchmarks/RESULTS.md, "The loop's own windows").
# holds: [c3]: the ice's fail-safe. A stop on ice spins the robot at rest (-0.3 rad/s), and the
# process noise walks it; the loop stopped in the passage above the ledge and, its heading turned
# towards the ledge, could certify no plan to leave (the stop's tubes centred on the ice's own
# braking are narrow enough to let it get there). hold-c3 holds the reference point on the route
# with the ice modelled: it keeps the heading and pulls the robot back to the route
# (benchmarks/RESULTS.md, "The stop under each failure").
# The models of the RESULTS are `dtmr train` followed by `dtmr calibrate --episodes 400 --rounds 3`.
recovery: {gamma: 0.75, eta_star: 0.25, p_meet_given_good: 0.8, p_meet_given_bad: 0.3, neighbors: 10, safety_horizon: 2.5, safety_check: backup, detection_confirm: 2, held_sets: {knn: 1, boundary: 2}, holds: [c3]}
# Training: segments outlast the 5 s horizon and each episode favours one controller (focus), so
# that every controller-failure pair has plans realised over the whole horizon to calibrate its
# joint tube on, also under f1, f2 and f4, where most controllers collide early; 300
# calibration episodes per label leave every pair the stop and c1 need with >= 19 of them
# (benchmarks/RESULTS.md, issue 9). The tubes are also calibrated per plan class, by the plan's
# path length over the 2.5 s safety horizon (mean planned speed 0.4, 0.6, 0.8, 1.0 m/s at the
# edges): a plan from rest or through a bend at 0.5 m/s deviates far less than one at 1.2 m/s,
# and one tube for both would be as wide as the fast plans make it (the room at the first bend
# is 0.4 m). Stops are a fifth of the segments, so that plans from rest are seen under every
# failure, not only before the onset. 60 fit episodes per label (not 20): the fit episodes give
# each class its tube's shape (the largest deviation per step), and with 20 the slow classes had
# so few fit plans that the shape was nearly flat while their calibration plans deviated 4-24x
# more late in the horizon; the one quantile then inflated the early steps too (c1 at 0.1 s in
# the from-rest class: 0.13 m instead of 0.04 m), and the robot stalled beside the ledge, where
# the backup check needs those early steps (benchmarks/RESULTS.md, "Fit episodes").
# boundary_support_share 0.05: the boundary scheme measures to a failure's support (the leaves
# where it is >= 5% of the training samples), not only to the leaves labelled with it. f5 (10%
# loss) lands in nominal's leaves, so its distance to its own leaves needed a radius of ~2 to be
# covered, and it was in nearly every set, also under the wind, and still missed beyond its level
# (benchmarks/RESULTS.md, "Support regions").
training: {episodes: 60, calibration_episodes: 300, start_jitter_xy: 0.1, start_jitter_theta: 0.05, dwell: [5.5, 9.0], stop_dwell: [5.5, 7.0], stop_probability: 0.2, focus: 0.5, plan_class_edges: [1.0, 1.5, 2.0, 2.5], boundary_support_share: 0.05}
