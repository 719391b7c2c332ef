# The checker library links only GMP and nlohmann-json; its tests also link verify/ (and the attack
# suite reach/'s exact interface, for the relabelling oracle: CGAL and its -frounding-math reach
# that test only). The corpus of certificates is generated once per build by the proofs_corpus
# fixture (make_corpus skips the work when nothing changed), so that no test regenerates it.
add_executable(make_corpus make_corpus.cpp)
target_link_libraries(make_corpus PRIVATE dtmr::verify dtmr::sha256)
dtmr_set_warnings(make_corpus)
add_test(NAME proofs_corpus
         COMMAND make_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus ${PROJECT_SOURCE_DIR})
set_tests_properties(proofs_corpus PROPERTIES FIXTURES_SETUP proofs_corpus TIMEOUT 1500
                     LABELS "proofs;slow")  # only the slow tests below need it

foreach(t checker attack)
  add_executable(proofs_${t}_test ${t}_test.cpp)
  target_link_libraries(proofs_${t}_test PRIVATE dtmr::proofs dtmr::verify
                        nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  target_compile_definitions(proofs_${t}_test PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      DTMR_BINARY_DIR="${PROJECT_BINARY_DIR}")
  dtmr_set_warnings(proofs_${t}_test)
  add_dependencies(proofs_${t}_test dtmr-check dtmr)
  dtmr_discover_tests(proofs_${t}_test LABELS proofs slow
                      PROPERTIES FIXTURES_REQUIRED proofs_corpus)
endforeach()
target_link_libraries(proofs_attack_test PRIVATE dtmr::geometry_exact)
dtmr_add_test(NAME proofs_sha256_test SOURCES sha256_test.cpp DEPS dtmr::sha256)

# The trusted base's size (proofs/SOUNDNESS.md): the sources of dtmr-check and of the libraries it
# may link (proofs/CMakeLists.txt refuses any other), relative to the source root; the test follows
# their #include "..." lines itself.
set(trusted_sources "")
foreach(t dtmr-check dtmr_proofs dtmr_sha256)
  get_target_property(dir ${t} SOURCE_DIR)
  get_target_property(sources ${t} SOURCES)
  foreach(s IN LISTS sources)
    cmake_path(ABSOLUTE_PATH s BASE_DIRECTORY ${dir})
    cmake_path(RELATIVE_PATH s BASE_DIRECTORY ${PROJECT_SOURCE_DIR})
    list(APPEND trusted_sources ${s})
  endforeach()
endforeach()
list(JOIN trusted_sources "," trusted_sources)
dtmr_add_test(NAME proofs_trusted_base_test SOURCES trusted_base_test.cpp)
target_compile_definitions(proofs_trusted_base_test PRIVATE
                           DTMR_TRUSTED_SOURCES="${trusted_sources}")
