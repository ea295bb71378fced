#include "palpa/centre/sample_block.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "palpa/centre/centre_schema.h"
#include "palpa/data/sample_fields.h"

namespace palpa::centre {

namespace {

// The element types of the sample arrays (PostgreSQL's pg_type oids, fixed since 7.x).
constexpr std::uint32_t kInt8Oid = 20;
constexpr std::uint32_t kFloat8Oid = 701;

// PostgreSQL's binary COPY is big-endian.
char* put16(char* at, std::uint16_t v) {
  at[0] = static_cast<char>(v >> 8);
  at[1] = static_cast<char>(v);
  return at + 2;
}

char* put32(char* at, std::uint32_t v) {
  for (int k = 3; k >= 0; --k) *at++ = static_cast<char>(v >> (8 * k));
  return at;
}

char* put64(char* at, std::uint64_t v) {
  for (int k = 7; k >= 0; --k) *at++ = static_cast<char>(v >> (8 * k));
  return at;
}

std::uint32_t get32(const char* at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(at[k]);
  return v;
}

std::uint64_t get64(const char* at) {
  std::uint64_t v = 0;
  for (int k = 0; k < 8; ++k) v = v << 8 | static_cast<unsigned char>(at[k]);
  return v;
}

// Where column k's elements start in its array (past the 20-byte header), or null unless the
// array is one-dimensional, of n elements of `type`, lower bound whatever.
const char* elements(const char* array, int length, std::size_t n, std::uint32_t type) {
  if (length < 20 || get32(array) != 1 || get32(array + 8) != type || get32(array + 12) != n) {
    return nullptr;
  }
  return array + 20;
}

}  // namespace

void appendSampleBlock(std::string& out, const std::array<unsigned char, 16>& uuid, int block,
                       std::span<const core::ServoSample> samples, SampleBlockScratch& scratch) {
  const std::size_t n = samples.size();
  // Column by column: kSampleFields' values of every sample, as bits, NaN flagged as NULL.
  scratch.bits.resize(n * data::kSampleFieldCount);
  scratch.null.resize(n * data::kSampleFieldCount);
  for (std::size_t i = 0; i < n; ++i) {
    data::visitSample(samples[i], [&](int k, auto value) {
      const std::size_t at = static_cast<std::size_t>(k) * n + i;
      if constexpr (std::is_same_v<decltype(value), double>) {
        scratch.null[at] = std::isnan(value) ? 1 : 0;
        scratch.bits[at] = std::bit_cast<std::uint64_t>(value);
      } else {
        scratch.null[at] = 0;
        scratch.bits[at] = static_cast<std::uint64_t>(value);
      }
    });
  }
  // The row: the field count, the uuid, the block's number and count, then an array a
  // column: dimensions, null flag, element type, length and lower bound, then each element
  // as a length (-1 for NULL) and its 8 bytes.
  const std::size_t start = out.size();
  out.resize(start + 2 + 20 + 8 + 8 + data::kSampleFieldCount * (4 + 20 + n * 12));
  char* at = out.data() + start;
  at = put16(at, static_cast<std::uint16_t>(3 + data::kSampleFieldCount));
  at = put32(at, 16);
  std::memcpy(at, uuid.data(), 16);
  at += 16;
  at = put32(at, 4);
  at = put32(at, static_cast<std::uint32_t>(block));
  at = put32(at, 4);
  at = put32(at, static_cast<std::uint32_t>(n));
  for (int k = 0; k < data::kSampleFieldCount; ++k) {
    const bool real = data::kSampleFields[k].kind == data::SampleKind::Real;
    const std::uint64_t* bits = scratch.bits.data() + static_cast<std::size_t>(k) * n;
    const unsigned char* null = scratch.null.data() + static_cast<std::size_t>(k) * n;
    char* length = at;
    at += 4;
    const bool anyNull = std::find(null, null + n, 1) != null + n;
    at = put32(at, 1);
    at = put32(at, anyNull ? 1 : 0);
    at = put32(at, real ? kFloat8Oid : kInt8Oid);
    at = put32(at, static_cast<std::uint32_t>(n));
    at = put32(at, 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (null[i] != 0) {
        at = put32(at, 0xffffffffu);  // NULL, as the station stores NaN
        continue;
      }
      at = put32(at, 8);
      at = put64(at, bits[i]);
    }
    put32(length, static_cast<std::uint32_t>(at - length - 4));
  }
  out.resize(static_cast<std::size_t>(at - out.data()));
}

std::size_t sampleBlockCount(const char* value, int length) {
  if (value == nullptr || length != 4) return 0;
  const std::uint32_t n = get32(value);
  return n <= kSamplesPerBlock ? n : 0;
}

bool readSampleBlock(std::span<const char* const> arrays, std::span<const int> lengths,
                     std::span<core::ServoSample> out) {
  if (arrays.size() != static_cast<std::size_t>(data::kSampleFieldCount) ||
      lengths.size() != arrays.size()) {
    return false;
  }
  const std::size_t n = out.size();
  // Each column's next element and the end of its array.
  std::array<const char*, data::kSampleFieldCount> at{};
  std::array<const char*, data::kSampleFieldCount> end{};
  for (int k = 0; k < data::kSampleFieldCount; ++k) {
    const bool real = data::kSampleFields[k].kind == data::SampleKind::Real;
    at[k] = elements(arrays[k], lengths[k], n, real ? kFloat8Oid : kInt8Oid);
    if (at[k] == nullptr) return false;
    end[k] = arrays[k] + lengths[k];
  }
  bool ok = true;
  // The next element of column k: its 8 bytes, or nothing for NULL (-1) or a bad length.
  const auto next = [&](int k, bool& null) -> std::uint64_t {
    null = false;
    if (end[k] - at[k] < 4) {
      ok = false;
      return 0;
    }
    const std::uint32_t size = get32(at[k]);
    at[k] += 4;
    if (size == 0xffffffffu) {
      null = true;
      return 0;
    }
    if (size != 8 || end[k] - at[k] < 8) {
      ok = false;
      return 0;
    }
    const std::uint64_t v = get64(at[k]);
    at[k] += 8;
    return v;
  };
  for (core::ServoSample& s : out) {
    data::assignSample(
        s,
        [&](int k) {
          bool null = false;
          const std::uint64_t v = next(k, null);
          if (null) ok = false;  // the schema has no NULL integer
          return static_cast<std::int64_t>(v);
        },
        [&](int k) {
          bool null = false;
          const std::uint64_t v = next(k, null);
          return null ? std::numeric_limits<double>::quiet_NaN() : std::bit_cast<double>(v);
        });
    if (!ok) return false;
  }
  return true;
}

}  // namespace palpa::centre
