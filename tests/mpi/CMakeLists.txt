# dtmr under mpirun against one process, byte for byte, and killed or failed runs resumed
# (docs/scale-out.md); the cases skip in a build without MPI.
dtmr_add_test(NAME scale_out_test SOURCES scale_out_test.cpp DEPS dtmr::common)
if(DTMR_WITH_MPI)
  set(dtmr_test_mpi 1)
else()
  set(dtmr_test_mpi 0)
endif()
target_compile_definitions(scale_out_test PRIVATE DTMR_EXE="$<TARGET_FILE:dtmr>"
                                                  DTMR_MPIEXEC="${MPIEXEC_EXECUTABLE}"
                                                  DTMR_TEST_MPI=${dtmr_test_mpi})
add_dependencies(scale_out_test dtmr)
