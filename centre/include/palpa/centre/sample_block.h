#pragma once

// A block of samples as the centre stores them (sample_blocks, schema version 2): one
// PostgreSQL array a kSampleFields column, in PostgreSQL's binary format, written into a
// binary COPY row and read back from a binary result.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/servo_sample.h"

namespace palpa::centre {

// What appendSampleBlock reuses from one block to the next, so a session's blocks allocate once.
struct SampleBlockScratch {
  std::vector<std::uint64_t> bits;  // kSampleFieldCount x n values, column by column
  std::vector<unsigned char> null;  // the same shape: 1 for NaN, stored as NULL
};

// One row of sample_blocks in a binary COPY, appended to `out`: the session's uuid, the
// block's number and count, then one array a kSampleFields column, of the n = samples.size()
// (1..kSamplesPerBlock) samples in order, big-endian: integers and doubles bit for bit, NaN
// as NULL, as the station stores it.
void appendSampleBlock(std::string& out, const std::array<unsigned char, 16>& uuid, int block,
                       std::span<const core::ServoSample> samples, SampleBlockScratch& scratch);

// A block's sample_count from its INTEGER value in the binary format (4 bytes, big-endian),
// or 0 unless it is one of 1..kSamplesPerBlock (the schema's bounds), so that a damaged or
// hostile server cannot make the reader allocate what it likes.
std::size_t sampleBlockCount(const char* value, int length);

// The n = out.size() samples of one block from its kSampleFieldCount arrays (arrays[k] and
// lengths[k]: column k's value in the binary format, in kSampleFields' order), bit for bit,
// NULL as NaN. False, leaving `out` partly filled, unless every array is one-dimensional, of n
// elements of the column's type, with no NULL in an integer column.
bool readSampleBlock(std::span<const char* const> arrays, std::span<const int> lengths,
                     std::span<core::ServoSample> out);

}  // namespace palpa::centre
