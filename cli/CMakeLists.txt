# The default scenarios are embedded so that `dtmr demo` runs from anywhere.
set(DTMR_EMBEDDED_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/cli/embedded_scenarios.hpp)
foreach(s paper_sim jackal_lab jackal_ellipse)
  string(TOUPPER ${s} S)
  file(READ ${PROJECT_SOURCE_DIR}/scenarios/${s}.yaml DTMR_${S}_YAML)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/${s}.yaml)
endforeach()
configure_file(embedded_scenarios.hpp.in ${DTMR_EMBEDDED_HEADER} @ONLY)

add_executable(dtmr main.cpp options.cpp simulate_command.cpp demo_command.cpp tree_command.cpp
               recovery_command.cpp certify_command.cpp check_command.cpp trusted_command.cpp
               audit_command.cpp calibrate_command.cpp job_options.cpp campaign_report.cpp)
target_include_directories(dtmr PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(dtmr PRIVATE dtmr::sim dtmr::trees dtmr::recovery dtmr::verify dtmr::proofs
                                   CLI11::CLI11)
dtmr_set_warnings(dtmr)
install(TARGETS dtmr EXPORT dtmrTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
