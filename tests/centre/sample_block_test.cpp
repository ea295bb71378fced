// A block of samples through the centre's binary format and back, without a server: every
// column bit for bit (NaN as NULL and back, the integers' full 64 bits), and every malformed
// array refused rather than read past its end.
#include "palpa/centre/sample_block.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "palpa/centre/centre_schema.h"
#include "palpa/data/sample_fields.h"

namespace palpa::centre {
namespace {

std::uint32_t get32(const char* at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = v << 8 | static_cast<unsigned char>(at[k]);
  return v;
}

// The fields of one binary COPY row: each one's start and length.
struct Row {
  std::vector<const char*> fields;
  std::vector<int> lengths;
};

Row splitRow(const std::string& row) {
  Row r;
  const int count = static_cast<unsigned char>(row[0]) << 8 | static_cast<unsigned char>(row[1]);
  const char* at = row.data() + 2;
  for (int k = 0; k < count; ++k) {
    const int length = static_cast<int>(get32(at));
    r.fields.push_back(at + 4);
    r.lengths.push_back(length);
    at += 4 + length;
  }
  EXPECT_EQ(at, row.data() + row.size()) << "the row's fields fill it exactly";
  return r;
}

// Samples whose every column differs from every other and from sample to sample, with the
// edge values a recording can hold: NaN, infinities, -0, subnormals, integers past 2^53.
std::vector<core::ServoSample> edgeSamples(std::size_t n) {
  std::vector<core::ServoSample> samples(n);
  for (std::size_t i = 0; i < n; ++i) {
    core::ServoSample& s = samples[i];
    int k = 0;
    data::assignSample(
        s, [&](int) { return static_cast<std::int64_t>(0x7ff0'0000'0000'0000ULL + i * 97 + k++); },
        [&](int) {
          const int column = k++;
          switch ((i + static_cast<std::size_t>(column)) % 7) {
            case 0:
              return std::numeric_limits<double>::quiet_NaN();
            case 1:
              return std::numeric_limits<double>::infinity();
            case 2:
              return -0.0;
            case 3:
              return std::numeric_limits<double>::denorm_min() * static_cast<double>(i + 1);
            default:
              return std::sin(static_cast<double>(i * 37 + column)) * 1e3;
          }
        });
    s.tick = i / 2;
    s.hand = static_cast<std::uint8_t>(i % 2);
  }
  return samples;
}

// Every column of a and b holds the same bits (NaN as NaN).
void expectSameBits(const core::ServoSample& a, const core::ServoSample& b, std::size_t i) {
  std::vector<std::uint64_t> bitsA, bitsB;
  const auto collect = [](std::vector<std::uint64_t>& out) {
    return [&out](int, auto v) {
      if constexpr (std::is_same_v<decltype(v), double>) {
        out.push_back(std::isnan(v) ? 0x7ff8'0000'0000'0000ULL : std::bit_cast<std::uint64_t>(v));
      } else {
        out.push_back(static_cast<std::uint64_t>(v));
      }
    };
  };
  data::visitSample(a, collect(bitsA));
  data::visitSample(b, collect(bitsB));
  for (std::size_t k = 0; k < bitsA.size(); ++k) {
    ASSERT_EQ(bitsA[k], bitsB[k]) << "sample " << i << ", column " << data::kSampleFields[k].column;
  }
}

TEST(SampleBlock, EveryColumnRoundTripsBitForBit) {
  const std::vector<core::ServoSample> samples = edgeSamples(kSamplesPerBlock);
  const std::array<unsigned char, 16> uuid = {1, 2,  3,  4,  5,  6,  7,  8,
                                              9, 10, 11, 12, 13, 14, 15, 16};
  std::string row;
  SampleBlockScratch scratch;
  appendSampleBlock(row, uuid, 41, samples, scratch);
  const Row r = splitRow(row);
  ASSERT_EQ(r.fields.size(), 3u + data::kSampleFieldCount);
  EXPECT_EQ(std::memcmp(r.fields[0], uuid.data(), 16), 0);
  EXPECT_EQ(get32(r.fields[1]), 41u);
  EXPECT_EQ(get32(r.fields[2]), static_cast<std::uint32_t>(kSamplesPerBlock));
  std::vector<core::ServoSample> back(samples.size());
  ASSERT_TRUE(
      readSampleBlock(std::span(r.fields).subspan(3), std::span(r.lengths).subspan(3), back));
  for (std::size_t i = 0; i < samples.size(); ++i) expectSameBits(samples[i], back[i], i);
}

TEST(SampleBlock, ScratchReusedForAShorterBlockWritesOnlyItsSamples) {
  const std::vector<core::ServoSample> samples = edgeSamples(300);
  const std::array<unsigned char, 16> uuid{};
  SampleBlockScratch scratch;
  std::string first, second;
  appendSampleBlock(first, uuid, 0, samples, scratch);
  appendSampleBlock(second, uuid, 1, std::span(samples).subspan(0, 7), scratch);
  const Row r = splitRow(second);
  std::vector<core::ServoSample> back(7);
  ASSERT_TRUE(
      readSampleBlock(std::span(r.fields).subspan(3), std::span(r.lengths).subspan(3), back));
  for (std::size_t i = 0; i < back.size(); ++i) expectSameBits(samples[i], back[i], i);
}

TEST(SampleBlock, MalformedArraysAreRefused) {
  const std::vector<core::ServoSample> samples = edgeSamples(5);
  std::string row;
  SampleBlockScratch scratch;
  appendSampleBlock(row, {}, 0, samples, scratch);
  const Row r = splitRow(row);
  std::vector<const char*> arrays(r.fields.begin() + 3, r.fields.end());
  std::vector<int> lengths(r.lengths.begin() + 3, r.lengths.end());
  std::vector<core::ServoSample> back(5);
  ASSERT_TRUE(readSampleBlock(arrays, lengths, back));
  // More samples asked for than the arrays hold, or fewer.
  std::vector<core::ServoSample> six(6), four(4);
  EXPECT_FALSE(readSampleBlock(arrays, lengths, six));
  EXPECT_FALSE(readSampleBlock(arrays, lengths, four));
  // A column missing.
  EXPECT_FALSE(readSampleBlock(std::span(arrays).subspan(1), std::span(lengths).subspan(1), back));
  // An array cut short: its last element's bytes are not there.
  std::vector<int> cut = lengths;
  cut.back() -= 3;
  EXPECT_FALSE(readSampleBlock(arrays, cut, back));
  // A header shorter than an array's.
  std::vector<int> tiny = lengths;
  tiny[0] = 12;
  EXPECT_FALSE(readSampleBlock(arrays, tiny, back));
  // A double column's array where the tick's (bigint) should be.
  int real = 0;
  while (data::kSampleFields[real].kind != data::SampleKind::Real) ++real;
  std::vector<const char*> swapped = arrays;
  std::vector<int> swappedLengths = lengths;
  swapped[0] = arrays[real];
  swappedLengths[0] = lengths[real];
  EXPECT_FALSE(readSampleBlock(swapped, swappedLengths, back));
  // A NULL in the tick column, well formed (its length -1 and no value bytes), as a double
  // column's NULL is and reads.
  std::string nulled(arrays[0], 20);
  nulled.append("\xff\xff\xff\xff", 4);
  nulled.append(arrays[0] + 20 + 12, static_cast<std::size_t>(lengths[0]) - 20 - 12);
  std::vector<const char*> withNull = arrays;
  std::vector<int> withNullLengths = lengths;
  withNull[0] = nulled.data();
  withNullLengths[0] = static_cast<int>(nulled.size());
  EXPECT_FALSE(readSampleBlock(withNull, withNullLengths, back));
  // The same NULL in a double column reads as NaN.
  std::string nan(arrays[real], 20);
  nan.append("\xff\xff\xff\xff", 4);
  nan.append(arrays[real] + 20 + 12, static_cast<std::size_t>(lengths[real]) - 20 - 12);
  std::vector<const char*> withNan = arrays;
  std::vector<int> withNanLengths = lengths;
  withNan[real] = nan.data();
  withNanLengths[real] = static_cast<int>(nan.size());
  ASSERT_TRUE(readSampleBlock(withNan, withNanLengths, back));
  double first = 0.0;
  data::visitSample(back[0], [&](int k, auto v) {
    if (k == real) first = static_cast<double>(v);
  });
  EXPECT_TRUE(std::isnan(first));
}

TEST(SampleBlock, ACountOutsideTheSchemasBoundsIsRefused) {
  const auto count = [](std::uint32_t n, int length = 4) {
    const char value[4] = {static_cast<char>(n >> 24), static_cast<char>(n >> 16),
                           static_cast<char>(n >> 8), static_cast<char>(n)};
    return sampleBlockCount(value, length);
  };
  EXPECT_EQ(count(1), 1u);
  EXPECT_EQ(count(1000), 1000u);
  EXPECT_EQ(count(0), 0u);
  EXPECT_EQ(count(1001), 0u);
  EXPECT_EQ(count(0xffffffffu), 0u);  // -1, or 4 billion: never allocated
  EXPECT_EQ(count(1000, 8), 0u);      // not an INTEGER
  EXPECT_EQ(sampleBlockCount(nullptr, -1), 0u);
}

}  // namespace
}  // namespace palpa::centre
