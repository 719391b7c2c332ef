dtmr_add_library(NAME mpc
  SOURCES unicycle.cpp reference.cpp pure_pursuit.cpp
  PUBLIC_DEPS dtmr::common dtmr::geometry Eigen3::Eigen)
