#include "common/byte_stream.hpp"

#include <bit>
#include <limits>

#include "common/input_error.hpp"

namespace dtmr {

void ByteWriter::U64(std::uint64_t v) {
  for (int b = 0; b < 8; ++b) bytes_.push_back(static_cast<char>((v >> (8 * b)) & 0xffu));
}

void ByteWriter::F64(double v) {
  U64(std::bit_cast<std::uint64_t>(v));
}

void ByteWriter::Str(std::string_view s) {
  U64(s.size());
  bytes_.append(s);
}

void ByteWriter::F64s(const std::vector<double>& v) {
  U64(v.size());
  for (double x : v) F64(x);
}

void ByteReader::Fail(const std::string& why) const {
  throw InputError(source_, 0, "",
                   "corrupt job record at byte " + std::to_string(at_) + " of " +
                       std::to_string(bytes_.size()) + ": " + why);
}

std::uint64_t ByteReader::U64() {
  if (bytes_.size() - at_ < 8) Fail("truncated (an integer expected)");
  std::uint64_t v = 0;
  for (int b = 0; b < 8; ++b)
    v |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[at_ + b])) << (8 * b);
  at_ += 8;
  return v;
}

int ByteReader::Int() {
  const std::int64_t v = I64();
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    Fail("integer " + std::to_string(v) + " out of range");
  return static_cast<int>(v);
}

bool ByteReader::Bool() {
  const std::uint64_t v = U64();
  if (v > 1) Fail("a flag is " + std::to_string(v) + ", not 0 or 1");
  return v == 1;
}

double ByteReader::F64() {
  return std::bit_cast<double>(U64());
}

std::size_t ByteReader::Count(std::size_t min_item_bytes) {
  const std::uint64_t n = U64();
  if (min_item_bytes > 0 && n > (bytes_.size() - at_) / min_item_bytes)
    Fail("a count of " + std::to_string(n) + " exceeds the bytes left");
  return static_cast<std::size_t>(n);
}

std::string ByteReader::Str() {
  const std::size_t n = Count(1);
  std::string s(bytes_.substr(at_, n));
  at_ += n;
  return s;
}

std::vector<double> ByteReader::F64s() {
  std::vector<double> v(Count(8));
  for (double& x : v) x = F64();
  return v;
}

void ByteReader::End() const {
  if (!AtEnd()) Fail(std::to_string(bytes_.size() - at_) + " bytes left over");
}

}  // namespace dtmr
