# MPI for the job-running commands (common/mpi_session.cpp, docs/scale-out.md): the option
# DTMR_WITH_MPI is on when Open MPI's C++ bindings target (MPI::MPI_CXX, Debian's libopenmpi-dev)
# is found, except in a sanitizer build (scripts/test --sanitize): Open MPI's start-up allocations
# are leak reports there, and the sanitizer stage has no mpirun tests to run. Without it every
# command runs as one process, as before; an `mpirun` start is then refused with a clear message.
find_package(MPI QUIET COMPONENTS CXX)
set(DTMR_MPI_DEFAULT OFF)
if(MPI_CXX_FOUND)
  set(DTMR_MPI_DEFAULT ON)
  if("${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${CMAKE_BUILD_TYPE}}" MATCHES "-fsanitize=")
    set(DTMR_MPI_DEFAULT OFF)
    message(STATUS "dtmr: MPI is off by default in a sanitizer build (-DDTMR_WITH_MPI=ON forces it)")
  endif()
endif()
option(DTMR_WITH_MPI "Run train/certify/audit/campaign across MPI ranks (needs MPI::MPI_CXX)"
       ${DTMR_MPI_DEFAULT})
if(DTMR_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "DTMR_WITH_MPI=ON needs MPI (apt-get install libopenmpi-dev openmpi-bin)")
endif()
if(DTMR_WITH_MPI)
  message(STATUS "dtmr: MPI ${MPI_CXX_VERSION} (${MPIEXEC_EXECUTABLE})")
endif()
