dtmr_add_library(NAME common
  SOURCES input_error.cpp csv.cpp atomic_file.cpp svg.cpp exact_double.cpp parallel.cpp statistics.cpp
          json.cpp angle.cpp version.cpp byte_stream.cpp job_runner.cpp mpi_session.cpp utf8.cpp
  PUBLIC_DEPS Threads::Threads nlohmann_json::nlohmann_json)
set_source_files_properties(version.cpp PROPERTIES COMPILE_DEFINITIONS DTMR_VERSION="${PROJECT_VERSION}")
# Only mpi_session.cpp includes mpi.h; the rest of dtmr knows nothing of MPI.
if(DTMR_WITH_MPI)
  target_link_libraries(dtmr_common PRIVATE MPI::MPI_CXX)
  set_source_files_properties(mpi_session.cpp PROPERTIES COMPILE_DEFINITIONS DTMR_WITH_MPI)
endif()
# For tests and benchmarks that count allocations; it replaces the program's global operator new,
# so it is not part of dtmr_common and not installed.
add_library(dtmr_allocation_counter STATIC testing/allocation_counter.cpp)
add_library(dtmr::allocation_counter ALIAS dtmr_allocation_counter)
target_include_directories(dtmr_allocation_counter PUBLIC ${PROJECT_SOURCE_DIR})
dtmr_set_warnings(dtmr_allocation_counter)
