// The recorder thread: every sample a producer pushes is written once (5 s at 1 kHz) and the
// pushes allocate nothing, events are derived from the samples' bits as they begin, stop()
// drains the ring, and a full disk or a read-only database is survived: errors counted,
// samples kept and written once possible.
#include "palpa/data/recorder.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "alloc_counter.h"
#include "palpa/core/load_error.h"
#include "store_test_support.h"

namespace palpa::data {
namespace {

using test::RawDb;
using test::sampleAt;
using test::sessionStart;
using test::TempDir;

std::int64_t beginSession(const std::string& path) {
  SessionStore store(path);
  return store.beginSession(sessionStart("Ada"));
}

void push(core::SpscRing<core::ServoSample>& ring, const core::ServoSample& s) {
  while (!ring.push(s)) std::this_thread::yield();
}

void pushTicks(core::SpscRing<core::ServoSample>& ring, std::uint64_t first, std::uint64_t count) {
  for (std::uint64_t k = first; k < first + count; ++k) push(ring, sampleAt(k));
}

// Rows, lowest and highest tick and distinct ticks of the session: contiguous when
// rows == distinct == highest - lowest + 1.
struct TickSpan {
  std::int64_t rows, lowest, highest, distinct;
};

TickSpan ticksOf(const std::string& path, std::int64_t session) {
  RawDb db(path);
  const std::string where = " FROM samples WHERE session_id = " + std::to_string(session);
  return {db.integer("SELECT count(*)" + where),
          db.integer("SELECT coalesce(min(tick), -1)" + where),
          db.integer("SELECT coalesce(max(tick), -1)" + where),
          db.integer("SELECT count(DISTINCT tick)" + where)};
}

TEST(Recorder, WritesEverySampleOfFiveSecondsAt1kHz) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  // A ring smaller than the run, so the producer outruns the recorder and has to wait for it.
  core::SpscRing<core::ServoSample> ring(1024);
  RecorderSettings settings;
  settings.flushEvery_s = 0.002;
  settings.batch = 256;
  Recorder recorder(path, session, ring, settings);
  recorder.start();
  // The servo's side: pushing while the recorder writes allocates nothing on its thread.
  std::size_t producerAllocations = 1;
  std::thread producer([&] {
    const std::size_t before = palpa::test::allocationCountOnThisThread();
    pushTicks(ring, 0, 5 * 1000);
    producerAllocations = palpa::test::allocationCountOnThisThread() - before;
  });
  producer.join();
  recorder.stop();
  EXPECT_EQ(producerAllocations, 0u);

  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, 5000);
  EXPECT_EQ(ticks.distinct, 5000);
  EXPECT_EQ(ticks.lowest, 0);
  EXPECT_EQ(ticks.highest, 4999);
  const RecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.samplesWritten, 5000u);
  EXPECT_EQ(stats.samplesPending, 0u);
  EXPECT_EQ(stats.errors, 0u);
  EXPECT_TRUE(stats.lastError.empty());
  EXPECT_GE(stats.transactions, 1u);
  SessionStore store(path);
  EXPECT_EQ(store.session(session).samples, 5000);
  EXPECT_TRUE(store.events(session).empty());           // no event bits were set
  EXPECT_EQ(store.session(session).status, "running");  // ending is the app's call
}

TEST(Recorder, TheThreadFlushesOnItsOwnBetweenStartAndStop) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  core::SpscRing<core::ServoSample> ring(4096);
  RecorderSettings settings;
  settings.flushEvery_s = 0.005;
  Recorder recorder(path, session, ring, settings);
  recorder.start();
  pushTicks(ring, 0, 300);
  // A wait for the thread, not a timing requirement: the limit is far beyond any flush.
  const auto giveUp = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (recorder.stats().samplesWritten < 300 && std::chrono::steady_clock::now() < giveUp) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(recorder.stats().samplesWritten, 300u);
  EXPECT_EQ(ticksOf(path, session).rows, 300);  // visible to other connections while running
  recorder.stop();
}

TEST(Recorder, StopDrainsEverythingPushedBeforeIt) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  core::SpscRing<core::ServoSample> ring(8192);
  RecorderSettings settings;
  settings.flushEvery_s = 3600.0;  // the thread would not flush on its own within the test
  settings.batch = 100;
  Recorder recorder(path, session, ring, settings);
  recorder.start();
  pushTicks(ring, 0, 7000);
  recorder.stop();
  EXPECT_EQ(ticksOf(path, session).rows, 7000);
  EXPECT_EQ(ring.size(), 0u);
  // And without a thread at all: stop() still drains and writes.
  pushTicks(ring, 7000, 500);
  recorder.stop();
  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, 7500);
  EXPECT_EQ(ticks.highest, 7499);
  EXPECT_EQ(recorder.stats().samplesWritten, 7500u);
}

TEST(Recorder, DerivesEventsFromTheSamplesBits) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  core::SpscRing<core::ServoSample> ring(1024);
  Recorder recorder(path, session, ring);
  std::vector<core::ServoSample> samples;
  for (std::uint64_t k = 0; k < 100; ++k) {
    core::ServoSample s = sampleAt(k);
    s.time_s = static_cast<double>(k) * 1e-3;  // tick k at k ms
    s.toolEvents = 0;
    samples.push_back(s);
  }
  samples[10].toolEvents = core::kGraspStarted;
  samples[10].graspId = 4;
  samples[20].toolEvents = core::kGraspEnded | core::kDeviceUnread;  // unread: not an event
  samples[20].graspId = 4;
  samples[30].toolEvents = core::kContactStarted;
  samples[40].toolEvents = core::kContactEnded;
  samples[50].toolEvents = core::kGraspMissed;
  // Described but not recorded (servo_sample.h): another event or the samples tell them.
  samples[55].toolEvents = core::kBuildFailed | core::kLatticeDropped;
  // The clamp holds for six ticks: one force_limit where it begins; again at 80.
  for (const int k : {60, 61, 62, 63, 64, 65, 80}) {
    samples[k].safetyEvents = core::kClamped;
    samples[k].simForce_mN[0] = 6000.0;
    samples[k].simForce_mN[1] = 0.0;
    samples[k].simForce_mN[2] = 0.0;
    samples[k].force_mN[0] = 4000.0;
    samples[k].force_mN[1] = 0.0;
    samples[k].force_mN[2] = 0.0;
  }
  // Sustained load begins at 63 under the clamp, rate limiting joins at 64.
  for (int k = 63; k < 70; ++k) samples[k].safetyEvents |= core::kSustainedLoad;
  for (int k = 64; k < 66; ++k) samples[k].safetyEvents |= core::kRateLimited;
  samples[80].safetyEvents |= core::kWatchdog | core::kBadPose;
  for (const core::ServoSample& s : samples) push(ring, s);
  recorder.flush();

  SessionStore store(path);
  const std::vector<SessionEvent> events = store.events(session);
  struct Expected {
    std::int64_t t_us;
    const char* kind;
    const char* detail;
  };
  const std::vector<Expected> expected = {
      {10000, "grasp_start", "grasp 4"},
      {20000, "grasp_end", "grasp 4"},
      {30000, "contact_start", ""},
      {40000, "contact_end", ""},
      {50000, "grasp_missed", ""},
      {60000, "force_limit", "simulated 6.000 N clamped to 4.000 N"},
      {63000, "safety", "sustained_load"},
      {64000, "safety", "rate_limited"},
      {80000, "force_limit", "simulated 6.000 N clamped to 4.000 N"},
      {80000, "safety", "bad_pose,watchdog"},
  };
  ASSERT_EQ(events.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_EQ(events[k].t_us, expected[k].t_us) << k;
    EXPECT_EQ(events[k].kind, expected[k].kind) << k;
    EXPECT_EQ(events[k].detail, expected[k].detail) << k;
  }
}

TEST(Recorder, EdgesCarryAcrossFlushesAndRingLossIsRecorded) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  core::SpscRing<core::ServoSample> ring(1024);
  Recorder recorder(path, session, ring);
  core::ServoSample s = sampleAt(0);
  s.time_s = 0.0;
  s.safetyEvents = core::kClamped;
  push(ring, s);
  recorder.flush();
  // Still clamped in the next flush: no new event. Then ticks 2..9 never arrive.
  s.tick = 1;
  s.time_s = 0.001;
  push(ring, s);
  s.tick = 10;
  s.time_s = 0.010;
  s.safetyEvents = 0;
  push(ring, s);
  recorder.flush();
  SessionStore store(path);
  const std::vector<SessionEvent> events = store.events(session);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, "force_limit");
  EXPECT_EQ(events[1].kind, "error");
  EXPECT_EQ(events[1].t_us, 10000);
  EXPECT_NE(events[1].detail.find("8 samples lost"), std::string::npos) << events[1].detail;
  EXPECT_EQ(recorder.stats().samplesWritten, 3u);
}

TEST(Recorder, AFullDiskKeepsSamplesPendingAndWritesThemOnceThereIsRoom) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  core::SpscRing<core::ServoSample> ring(8192);
  Recorder recorder(path, session, ring);
  pushTicks(ring, 0, 500);
  recorder.flush();
  ASSERT_EQ(recorder.stats().samplesWritten, 500u);

  recorder.restrictForTests(1, false);  // the file may not grow by a page
  pushTicks(ring, 500, 3000);
  recorder.flush();
  pushTicks(ring, 3500, 2000);
  recorder.flush();
  RecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.errors, 2u);
  EXPECT_EQ(stats.samplesPending, 5000u);
  EXPECT_EQ(stats.samplesWritten, 500u);
  EXPECT_NE(stats.lastError.find("full"), std::string::npos) << stats.lastError;
  EXPECT_NE(stats.lastError.find(path), std::string::npos) << stats.lastError;
  EXPECT_EQ(ticksOf(path, session).rows, 500);  // what was written stays
  {
    RawDb db(path);
    EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  }

  recorder.restrictForTests(0, false);  // room again
  pushTicks(ring, 5500, 100);
  recorder.stop();
  stats = recorder.stats();
  EXPECT_EQ(stats.samplesWritten, 5600u);
  EXPECT_EQ(stats.samplesPending, 0u);
  EXPECT_EQ(stats.errors, 2u);
  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, 5600);
  EXPECT_EQ(ticks.distinct, 5600);
  EXPECT_EQ(ticks.lowest, 0);
  EXPECT_EQ(ticks.highest, 5599);
  SessionStore store(path);
  EXPECT_EQ(store.session(session).samples, 5600);
}

TEST(Recorder, AReadOnlyDatabaseIsReportedWithoutACrash) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSession(path);
  core::SpscRing<core::ServoSample> ring(4096);
  RecorderSettings settings;
  settings.flushEvery_s = 0.001;
  Recorder recorder(path, session, ring, settings);
  recorder.restrictForTests(0, true);
  pushTicks(ring, 0, 100);
  recorder.flush();
  RecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.errors, 1u);
  EXPECT_EQ(stats.samplesPending, 100u);
  EXPECT_NE(stats.lastError.find("readonly"), std::string::npos) << stats.lastError;
  // The thread keeps failing and keeps everything.
  recorder.start();
  pushTicks(ring, 100, 1000);
  recorder.stop();
  stats = recorder.stats();
  EXPECT_GE(stats.errors, 2u);
  EXPECT_EQ(stats.samplesPending, 1100u);
  EXPECT_EQ(stats.samplesWritten, 0u);
  EXPECT_EQ(ticksOf(path, session).rows, 0);
}

TEST(Recorder, RefusesASessionThatDoesNotExist) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  core::SpscRing<core::ServoSample> ring(16);
  EXPECT_THROW(Recorder(path, 42, ring), LoadError);
}

}  // namespace
}  // namespace palpa::data
