# The checker library links only GMP and nlohmann-json; this test also links verify/ to produce
# certificates of the shipped scenario, and reach/ as the oracle of mutated statements.
dtmr_add_test(NAME proofs_checker_test SOURCES checker_test.cpp
  DEPS dtmr::proofs dtmr::verify nlohmann_json::nlohmann_json LABELS slow)
add_dependencies(proofs_checker_test dtmr-check)
dtmr_add_test(NAME proofs_sha256_test SOURCES sha256_test.cpp DEPS dtmr::sha256)
