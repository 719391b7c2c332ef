#pragma once
// A job's result as bytes (common/job_runner.hpp): written by one process, read by another (an
// MPI rank, or a resumed run reading its records). Integers are little-endian of fixed width and
// a double is its IEEE-754 bit pattern, so a value read back is the value written, bit for bit
// (nan payloads and the sign of zero included): outputs built from read-back results are the
// outputs of the process that computed them.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace dtmr {

class ByteWriter {
 public:
  void U64(std::uint64_t v);
  void I64(std::int64_t v) { U64(static_cast<std::uint64_t>(v)); }
  void Bool(bool v) { U64(v ? 1 : 0); }
  void F64(double v);
  void Str(std::string_view s);  // length, then the bytes
  void F64s(const std::vector<double>& v);
  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

// Reads what a ByteWriter wrote, in the same order. A read past the end, a length beyond the
// rest or a Bool that is neither 0 nor 1 throws InputError naming `source` (a record file, or
// "rank 2"), as does End() with bytes left over.
class ByteReader {
 public:
  ByteReader(std::string_view bytes, std::string source)
      : bytes_(bytes), source_(std::move(source)) {}
  std::uint64_t U64();
  std::int64_t I64() { return static_cast<std::int64_t>(U64()); }
  int Int();  // an I64 that must fit an int
  bool Bool();
  double F64();
  std::string Str();
  std::vector<double> F64s();
  // A count of items of at least `min_item_bytes` each, checked against the bytes left.
  std::size_t Count(std::size_t min_item_bytes = 1);
  bool AtEnd() const { return at_ == bytes_.size(); }
  void End() const;  // throws unless every byte was read

 private:
  [[noreturn]] void Fail(const std::string& why) const;
  std::string_view bytes_;
  std::string source_;
  std::size_t at_ = 0;
};

}  // namespace dtmr
