// The spill file on its own: a merge repeated after a crash between its commits and the
// file's deletion adds nothing twice, a short last chunk (a process killed in a write) is
// left out, and a damaged chunk is reported and the file kept.
#include "../../data/src/sample_spill.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <utility>
#include <vector>

#include "palpa/core/load_error.h"
#include "store_test_support.h"

namespace palpa::data {
namespace {

using test::beginSessionIn;
using test::RawDb;
using test::sampleAt;
using test::sessionStart;
using test::TempDir;

std::vector<core::ServoSample> ticks(std::uint64_t first, std::uint64_t count) {
  std::vector<core::ServoSample> out;
  for (std::uint64_t k = first; k < first + count; ++k) out.push_back(sampleAt(k));
  return out;
}

// A session in a new database at `path`, and its spill as a process that ended left it: one
// append of ticks [first, first + count) for each pair.
std::int64_t leaveSpill(const std::string& path,
                        std::initializer_list<std::pair<std::uint64_t, std::uint64_t>> appends) {
  SessionStore store(path);
  const std::int64_t session = store.beginSession(sessionStart("Ada"));
  SampleSpill spill(path, session);
  for (const auto& [first, count] : appends) spill.append(ticks(first, count), {}, 4096);
  return session;
}

std::int64_t rows(const std::string& path) {
  RawDb db(path);
  return db.integer("SELECT count(*) FROM samples");
}

TEST(SampleSpill, AMergeRepeatedAfterItsCommitsAddsNothingTwice) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  const std::int64_t session = beginSessionIn(path);
  const std::string file = SampleSpill::pathFor(path, session);
  const std::string copy = dir.file("copy");
  {
    SessionStore store(path);
    SampleSpill spill(path, session);
    const std::vector<core::ServoSample> samples = ticks(0, 1000);
    const std::vector<SessionEvent> events = {{7, "grasp_start", "grasp 1"}};
    spill.append(samples, events, 300);  // chunks of 300, 300, 300 and 100 samples
    EXPECT_EQ(spill.samples(), 1000u);
    std::filesystem::copy_file(file, copy);
    std::vector<core::ServoSample> buffer;
    std::uint64_t written = 0;
    spill.mergeInto(store, buffer, written);
    EXPECT_EQ(written, 1000u);
    EXPECT_TRUE(spill.empty());
    EXPECT_FALSE(std::filesystem::exists(file));
  }
  EXPECT_EQ(rows(path), 1000);
  // As if the process had died after the last commit, before the file was deleted.
  std::filesystem::rename(copy, file);
  SessionStore store(path);
  EXPECT_EQ(store.spilledSamplesMergedAtOpen(), 0u);
  EXPECT_TRUE(store.spillErrorAtOpen().empty()) << store.spillErrorAtOpen();
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_EQ(rows(path), 1000);
  EXPECT_EQ(store.session(session).samples, 1000);
  ASSERT_EQ(store.events(session).size(), 1u);
  EXPECT_EQ(store.events(session)[0].detail, "grasp 1");
}

TEST(SampleSpill, AMergeCutShortCountsTheChunksItCommitted) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  const std::int64_t session = beginSessionIn(path);
  SessionStore store(path);
  SampleSpill spill(path, session);
  spill.append(ticks(0, 1200), {}, 300);  // four chunks of 300
  // Room for about one chunk more: the file may grow by 30 pages, a chunk takes some 20.
  const std::int64_t pages = RawDb(path).integer("PRAGMA page_count");
  store.restrictForTests(pages + 30, false);
  std::vector<core::ServoSample> buffer;
  std::uint64_t written = 0;
  EXPECT_THROW(spill.mergeInto(store, buffer, written), LoadError);
  const std::int64_t stored = rows(path);
  EXPECT_GT(stored, 0);
  EXPECT_LT(stored, 1200);
  // What committed is counted as written and is no longer the spill's.
  EXPECT_EQ(static_cast<std::int64_t>(written), stored);
  EXPECT_EQ(spill.samples(), 1200u - written);
  store.restrictForTests(0, false);
  spill.mergeInto(store, buffer, written);
  EXPECT_EQ(written, 1200u);
  EXPECT_EQ(rows(path), 1200);
}

TEST(SampleSpill, AShortLastChunkIsLeftOut) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  const std::int64_t session = leaveSpill(path, {{0, 200}, {200, 50}});
  const std::string file = SampleSpill::pathFor(path, session);
  std::filesystem::resize_file(file, std::filesystem::file_size(file) - 10);
  SessionStore store(path);
  EXPECT_EQ(store.spilledSamplesMergedAtOpen(), 200u);
  EXPECT_TRUE(store.spillErrorAtOpen().empty()) << store.spillErrorAtOpen();
  EXPECT_FALSE(std::filesystem::exists(file));
  const std::vector<core::ServoSample> samples = store.samples(session);
  ASSERT_EQ(samples.size(), 200u);
  EXPECT_EQ(samples.front().tick, 0u);
  EXPECT_EQ(samples.back().tick, 199u);
  EXPECT_EQ(samples.back().time_s, sampleAt(199).time_s);
}

TEST(SampleSpill, ADamagedChunkIsReportedAndTheFileKept) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  const std::int64_t session = leaveSpill(path, {{0, 100}});
  const std::string file = SampleSpill::pathFor(path, session);
  {
    // One bit of the last sample flipped, as a power cut's torn page would.
    const std::streamoff at = static_cast<std::streamoff>(std::filesystem::file_size(file) - 100);
    std::fstream bytes(file, std::ios::in | std::ios::out | std::ios::binary);
    bytes.seekg(at);
    const char was = static_cast<char>(bytes.get());
    bytes.seekp(at);
    bytes.put(static_cast<char>(was ^ 0x01));
  }
  SessionStore store(path);
  EXPECT_EQ(store.spilledSamplesMergedAtOpen(), 0u);
  EXPECT_NE(store.spillErrorAtOpen().find("damaged"), std::string::npos)
      << store.spillErrorAtOpen();
  EXPECT_NE(store.spillErrorAtOpen().find(file), std::string::npos) << store.spillErrorAtOpen();
  EXPECT_TRUE(std::filesystem::exists(file));
  EXPECT_EQ(rows(path), 0);
}

TEST(SampleSpill, ASpillOfAnotherSampleLayoutIsRefusedAndKept) {
  TempDir dir;
  const std::string path = dir.file("s.db");
  const std::int64_t session = leaveSpill(path, {{0, 100}});
  const std::string file = SampleSpill::pathFor(path, session);
  {
    // The header's layout hash (after magic, version, sample size and session: byte 24) as
    // another build's, whose samples are as large but laid out otherwise.
    std::fstream bytes(file, std::ios::in | std::ios::out | std::ios::binary);
    bytes.seekg(24);
    const char was = static_cast<char>(bytes.get());
    bytes.seekp(24);
    bytes.put(static_cast<char>(was ^ 0x01));
  }
  SessionStore store(path);
  EXPECT_EQ(store.spilledSamplesMergedAtOpen(), 0u);
  EXPECT_NE(store.spillErrorAtOpen().find("layout"), std::string::npos) << store.spillErrorAtOpen();
  EXPECT_TRUE(std::filesystem::exists(file));
  EXPECT_EQ(rows(path), 0);
}

}  // namespace
}  // namespace palpa::data
