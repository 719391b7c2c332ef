# proofs/: the independent checker. dtmr::proofs and dtmr-check link ONLY GMP (gmpxx) and
# nlohmann-json: no dtmr::common, no CGAL, nothing else of dtmr (see SOUNDNESS.md).
# SHA-256 is a leaf with no dependencies: the checker prints the digest of its trusted inputs,
# and the toolkit (dtmr::common) digests scenario files with the same code.
add_library(dtmr_sha256 sha256.cpp)
add_library(dtmr::sha256 ALIAS dtmr_sha256)
set_target_properties(dtmr_sha256 PROPERTIES EXPORT_NAME sha256 OUTPUT_NAME dtmr_sha256)
target_include_directories(dtmr_sha256 PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/dtmr>)
target_compile_features(dtmr_sha256 PUBLIC cxx_std_20)
dtmr_set_warnings(dtmr_sha256)

add_library(dtmr_proofs checker.cpp)
add_library(dtmr::proofs ALIAS dtmr_proofs)
set_target_properties(dtmr_proofs PROPERTIES EXPORT_NAME proofs OUTPUT_NAME dtmr_proofs)
target_include_directories(dtmr_proofs PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/dtmr>)
target_compile_features(dtmr_proofs PUBLIC cxx_std_20)
target_link_libraries(dtmr_proofs PUBLIC dtmr_dep::gmp dtmr_sha256 PRIVATE nlohmann_json::nlohmann_json)
dtmr_set_warnings(dtmr_proofs)

add_executable(dtmr-check check_main.cpp)
target_link_libraries(dtmr-check PRIVATE dtmr_proofs)
dtmr_set_warnings(dtmr-check)
install(TARGETS dtmr_sha256 dtmr_proofs dtmr-check EXPORT dtmrTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES checker.hpp sha256.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/dtmr/proofs)

# Keep the trusted base small: fail the configure step if anything else gets linked in.
foreach(t dtmr_proofs dtmr-check)
  get_target_property(libs ${t} LINK_LIBRARIES)
  foreach(l IN LISTS libs)
    if(NOT l MATCHES "^(dtmr_proofs|dtmr_sha256|dtmr_dep::gmp|nlohmann_json::nlohmann_json)$")
      message(FATAL_ERROR "proofs/: ${t} may link only GMP and nlohmann-json, not '${l}'")
    endif()
  endforeach()
endforeach()
