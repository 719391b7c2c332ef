# The parser fuzz test (tests/fuzz/fuzz_main.cpp): base inputs written by dtmr itself, then a
# deterministic corpus of mutated scenarios, trees, samples, bounds, manifests, calibrations, certificates and
# trusted inputs (2500 in all), each fed to the dtmr command that reads it; every run must end by
# itself with exit 0, 1 or 2. Label `fuzz`.
add_executable(dtmr_fuzz fuzz_main.cpp)
target_compile_definitions(dtmr_fuzz PRIVATE DTMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_features(dtmr_fuzz PRIVATE cxx_std_20)
dtmr_set_warnings(dtmr_fuzz)
target_link_libraries(dtmr_fuzz PRIVATE nlohmann_json::nlohmann_json)
add_dependencies(dtmr_fuzz dtmr)

set(DTMR_FUZZ_CORPUS ${CMAKE_CURRENT_BINARY_DIR}/corpus)
add_test(NAME fuzz_corpus
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make_corpus.sh $<TARGET_FILE:dtmr> ${DTMR_FUZZ_CORPUS})
set_tests_properties(fuzz_corpus PROPERTIES FIXTURES_SETUP dtmr_fuzz_corpus LABELS fuzz TIMEOUT 600)

# Inputs per kind; DTMR_FUZZ_SCALE (a percentage, default 100) scales them, e.g. for a slower
# sanitizer build.
set(DTMR_FUZZ_SCALE 100 CACHE STRING "Percentage of the fuzz corpus to run")
foreach(entry scenario:700 tree:400 samples:300 bounds:300 manifest:100 calibration:200 certificate:300 trusted:200)
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 kind)
  list(GET parts 1 count)
  math(EXPR count "${count} * ${DTMR_FUZZ_SCALE} / 100")
  add_test(NAME fuzz_${kind}
           COMMAND dtmr_fuzz --dtmr $<TARGET_FILE:dtmr> --corpus ${DTMR_FUZZ_CORPUS} --kind ${kind}
                   --count ${count} --seed 1 --timeout 60 --jobs 1
                   --keep ${CMAKE_CURRENT_BINARY_DIR}/failures)
  set_tests_properties(fuzz_${kind} PROPERTIES FIXTURES_REQUIRED dtmr_fuzz_corpus LABELS fuzz
                                               TIMEOUT 1800)
endforeach()
