// dtmr-check: the standalone certificate checker (links only GMP and nlohmann-json).
#include "proofs/checker.hpp"

int main(int argc, char** argv) {
  return dtmr::proofs::CheckMain(std::vector<std::string>(argv + 1, argv + argc));
}
