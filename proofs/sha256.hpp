#pragma once
// SHA-256 (FIPS 180-4), a dependency-free leaf of the trusted base: the checker prints the digest
// of the trusted inputs it was given (so that a reviewer can pin them), and the toolkit digests
// scenario files with the same code, so that a certificate names the scenario it was made for.
#include <string>
#include <string_view>

namespace dtmr::proofs {

// Lower-case hexadecimal SHA-256 of `bytes` (64 characters).
std::string Sha256Hex(std::string_view bytes);

}  // namespace dtmr::proofs
