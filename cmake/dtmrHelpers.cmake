# Helpers to declare a stage library with uniform warnings, include paths and install rules.
#   dtmr_add_library(NAME stage SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...]
#                    [CGAL_SOURCES ... CGAL_DEPS ...])
# creates target dtmr_<stage> with alias dtmr::<stage>; headers are included as <stage/foo.hpp>.
# CGAL_SOURCES are the translation units that include CGAL: they are compiled in an object library
# of their own that links CGAL_DEPS (CGAL::CGAL or dtmr::geometry_exact), so CGAL's include paths,
# definitions and -frounding-math reach them and no other file of the stage; the stage links
# CGAL's libraries (GMP, MPFR) only, not its compile flags.
function(dtmr_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

function(dtmr_add_library)
  cmake_parse_arguments(A "" "NAME" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS;CGAL_SOURCES;CGAL_DEPS"
                        ${ARGN})
  set(t dtmr_${A_NAME})
  add_library(${t} ${A_SOURCES})
  if(A_CGAL_SOURCES)
    set(o dtmr_${A_NAME}_cgal)
    add_library(${o} OBJECT ${A_CGAL_SOURCES})
    target_include_directories(${o} PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_features(${o} PRIVATE cxx_std_20)
    target_link_libraries(${o} PRIVATE ${A_PUBLIC_DEPS} ${A_PRIVATE_DEPS} ${A_CGAL_DEPS})
    dtmr_set_warnings(${o})
    target_sources(${t} PRIVATE $<TARGET_OBJECTS:${o}>)
    # CGAL::CGAL's libraries without the target: linking the target, even as $<LINK_ONLY>,
    # would put its compile options on every file of the stage.
    get_target_property(cgal_libraries CGAL::CGAL INTERFACE_LINK_LIBRARIES)
    target_link_libraries(${t} PRIVATE ${cgal_libraries})
  endif()
  add_library(dtmr::${A_NAME} ALIAS ${t})
  set_target_properties(${t} PROPERTIES EXPORT_NAME ${A_NAME} OUTPUT_NAME dtmr_${A_NAME})
  target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/dtmr>
                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${t} PUBLIC cxx_std_20)
  target_link_libraries(${t} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_PRIVATE_DEPS})
  dtmr_set_warnings(${t})
  install(TARGETS ${t} EXPORT dtmrTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dtmr/${A_NAME}
          FILES_MATCHING PATTERN "*.hpp")
endfunction()

# dtmr_discover_tests(target [LABELS label...] [SLOW case...] [PROPERTIES name value...]):
# registers target's GoogleTest cases with ctest, each with every label, and the cases named in
# SLOW (Suite.Name) also with "slow" (minutes under the sanitizers: scripts/test --sanitize skips
# them). The labels are set by a file included after the discovered tests, not through
# gtest_discover_tests' PROPERTIES: a list value there ("long;slow") splits into key/value pairs
# on the way to the generated script, and the labels are lost.
function(dtmr_discover_tests target)
  cmake_parse_arguments(A "" "" "LABELS;SLOW;PROPERTIES" ${ARGN})
  set(list_var ${target}_discovered_tests)
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 TEST_LIST ${list_var}
                       PROPERTIES ${A_PROPERTIES})
  if(A_LABELS OR A_SLOW)
    set(f "${CMAKE_CURRENT_BINARY_DIR}/${target}_labels.cmake")
    file(WRITE "${f}" "")
    if(A_LABELS)
      file(APPEND "${f}" "if(${list_var})\n"
                         "  set_tests_properties(\${${list_var}} PROPERTIES LABELS \"${A_LABELS}\")\n"
                         "endif()\n")
    endif()
    set(slow ${A_LABELS} slow)
    foreach(case IN LISTS A_SLOW)  # a case renamed or gone is skipped, not an error
      file(APPEND "${f}" "list(FIND ${list_var} \"${case}\" at)\n"
                         "if(NOT at EQUAL -1)\n"
                         "  set_tests_properties(\"${case}\" PROPERTIES LABELS \"${slow}\")\n"
                         "endif()\n")
    endforeach()
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${f}")
  endif()
endfunction()

# dtmr_add_test(NAME name SOURCES ... DEPS ... [LABELS ...] [SLOW case...]
#               [PROPERTIES name value...] [BUILD_AFTER target...]): one GoogleTest executable
# registered with ctest (labels, slow cases and properties as dtmr_discover_tests), built after
# the BUILD_AFTER targets (the dtmr program a test runs).
function(dtmr_add_test)
  cmake_parse_arguments(A "" "NAME" "SOURCES;DEPS;LABELS;SLOW;PROPERTIES;BUILD_AFTER" ${ARGN})
  add_executable(${A_NAME} ${A_SOURCES})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${A_NAME} PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               DTMR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  dtmr_set_warnings(${A_NAME})
  dtmr_discover_tests(${A_NAME} LABELS ${A_LABELS} SLOW ${A_SLOW} PROPERTIES ${A_PROPERTIES})
  if(A_BUILD_AFTER)
    add_dependencies(${A_NAME} ${A_BUILD_AFTER})
  endif()
endfunction()
