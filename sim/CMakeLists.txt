dtmr_add_library(NAME sim
  SOURCES scenario.cpp plant.cpp runner.cpp episode_io.cpp controller_factory.cpp reference_clock.cpp
  PUBLIC_DEPS dtmr::common dtmr::geometry dtmr::mpc nlohmann_json::nlohmann_json
  PRIVATE_DEPS yaml-cpp dtmr::sha256)
