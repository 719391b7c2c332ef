# Installs dtmr into a scratch prefix and imports the Python package from there, from another
# directory, with only the install directory on PYTHONPATH (ctest: python_install_test).
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  WORKING_DIRECTORY ${WORK_DIR})
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(LAST_OUTPUT "${out}" PARENT_SCOPE)
endfunction()
file(MAKE_DIRECTORY ${WORK_DIR})
run(${CMAKE_COMMAND} --install ${DTMR_BINARY_DIR} --prefix ${WORK_DIR}/prefix)
set(site ${WORK_DIR}/prefix/${PYTHON_DIR})
run(${CMAKE_COMMAND} -E env PYTHONPATH=${site} ${PYTHON} ${CMAKE_CURRENT_LIST_DIR}/installed_check.py
    ${SCENARIO} ${site})
if(NOT LAST_OUTPUT MATCHES "\\(10, 3\\)")
  message(FATAL_ERROR "unexpected output: ${LAST_OUTPUT}")
endif()
message(STATUS "installed package: ${LAST_OUTPUT}")
