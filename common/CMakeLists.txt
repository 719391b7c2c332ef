dtmr_add_library(NAME common
  SOURCES input_error.cpp csv.cpp atomic_file.cpp svg.cpp exact_double.cpp parallel.cpp statistics.cpp
          json.cpp angle.cpp version.cpp
  PUBLIC_DEPS Threads::Threads nlohmann_json::nlohmann_json)
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS DTMR_VERSION="${PROJECT_VERSION}")
