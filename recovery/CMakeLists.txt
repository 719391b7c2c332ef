# recovery/: the training pipeline and the run-time monitor-and-recover loop.
dtmr_add_library(NAME recovery
  SOURCES confidence.cpp selection.cpp controller_bank.cpp evidence.cpp training_episode.cpp
          calibration.cpp audit.cpp loop_calibration.cpp
          training.cpp model.cpp recovery_loop.cpp run_io.cpp
  PUBLIC_DEPS dtmr::trees dtmr::reach dtmr::sim dtmr::mpc
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
