dtmr_add_library(NAME mpc
  SOURCES unicycle.cpp reference.cpp pure_pursuit.cpp brake_controller.cpp tracking_problem.cpp
          obstacle_halfplanes.cpp interior_point_qp.cpp riccati_kkt.cpp sqp_solver.cpp
          ipopt_solver.cpp mpc_controller.cpp solve_pool.cpp
  PUBLIC_DEPS dtmr::common dtmr::geometry Eigen3::Eigen
  PRIVATE_DEPS dtmr_dep::ipopt dtmr_dep::suitesparse)
