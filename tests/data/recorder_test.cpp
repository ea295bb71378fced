// The recorder thread: every sample a producer pushes is written once (5 s at 1 kHz) and the
// pushes allocate nothing, events are derived from the samples' bits as they begin, stop()
// drains the ring, and a full disk or a read-only database is survived: errors counted,
// samples kept and written once possible, in memory up to the cap and in the spill file
// beyond it, which is merged once the database takes writes again or, after a crash, at the
// next open.
#include "palpa/data/recorder.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <vector>

#include "../../data/src/sample_spill.h"
#include "alloc_counter.h"
#include "palpa/core/load_error.h"
#include "store_test_support.h"

namespace palpa::data {
namespace {

using test::beginSessionIn;
using test::RawDb;
using test::sampleAt;
using test::TempDir;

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
  const std::int64_t session = beginSessionIn(path);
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
  const std::int64_t session = beginSessionIn(path);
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
  const std::int64_t session = beginSessionIn(path);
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
  const std::int64_t session = beginSessionIn(path);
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

// Slip, crush and tear events say where the jaws held and, for damage, how far over its
// threshold, in a form a reader parses back (here with sscanf) to the recorded values.
TEST(Recorder, DamageEventsCarryTheirPositionAndSeverity) {
  TempDir dir;
  const std::string path = dir.file("d.db");
  const std::int64_t session = beginSessionIn(path);
  core::SpscRing<core::ServoSample> ring(1024);
  Recorder recorder(path, session, ring);
  for (std::uint64_t k = 0; k < 50; ++k) {
    core::ServoSample s = sampleAt(k);
    s.time_s = static_cast<double>(k) * 1e-3;
    s.toolEvents = 0;
    s.graspId = 7;
    s.contact_mm[0] = -21.25;
    s.contact_mm[1] = 3.5 + static_cast<double>(k);
    s.contact_mm[2] = 51.375;
    if (k == 10) s.toolEvents = core::kSlipped;
    if (k == 20) {
      s.toolEvents = core::kCrushed;
      s.damage = 1.625;
    }
    if (k == 30) {
      s.toolEvents = core::kTorn | core::kGraspEnded;
      s.damage = 1.0625;
    }
    push(ring, s);
  }
  recorder.flush();
  SessionStore store(path);
  const std::vector<SessionEvent> events = store.events(session);
  ASSERT_EQ(events.size(), 4u);
  EXPECT_EQ(events[0].kind, "slip");
  EXPECT_EQ(events[0].detail, "grasp 7 at (-21.25, 13.50, 51.38) mm");
  EXPECT_EQ(events[1].kind, "crush");
  EXPECT_EQ(events[1].t_us, 20000);
  EXPECT_EQ(events[1].detail, "grasp 7 at (-21.25, 23.50, 51.38) mm severity 1.625");
  EXPECT_EQ(events[2].kind, "grasp_end");
  EXPECT_EQ(events[3].kind, "tear");
  unsigned long long grasp = 0;
  double x = 0, y = 0, z = 0, severity = 0;
  ASSERT_EQ(std::sscanf(events[3].detail.c_str(), "grasp %llu at (%lf, %lf, %lf) mm severity %lf",
                        &grasp, &x, &y, &z, &severity),
            5)
      << events[3].detail;
  EXPECT_EQ(grasp, 7u);
  EXPECT_NEAR(x, -21.25, 1e-9);
  EXPECT_NEAR(y, 33.5, 1e-9);
  EXPECT_NEAR(z, 51.375, 0.0051);  // to 10 um
  EXPECT_NEAR(severity, 1.0625, 0.0005);
}

TEST(Recorder, EdgesCarryAcrossFlushesAndRingLossIsRecorded) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSessionIn(path);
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
  const std::int64_t session = beginSessionIn(path);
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
  const std::int64_t session = beginSessionIn(path);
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

// A sample as sampleAt(tick) made it, after the spill and the database: the fields that
// would show a shifted record or a torn one.
void expectSampleOfTick(const core::ServoSample& s, std::uint64_t tick) {
  const core::ServoSample made = sampleAt(tick);
  EXPECT_EQ(s.tick, tick);
  EXPECT_EQ(s.time_s, made.time_s) << tick;
  EXPECT_EQ(s.force_mN[2], made.force_mN[2]) << tick;
  EXPECT_EQ(s.orientation[3], made.orientation[3]) << tick;
  EXPECT_EQ(s.busy_us, made.busy_us) << tick;
  EXPECT_EQ(s.graspId, made.graspId) << tick;
}

TEST(Recorder, AMinuteOfFullDiskSpillsBeyondTheCapAndMergesInTickOrder) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSessionIn(path);
  const std::string spill = SampleSpill::pathFor(path, session);
  core::SpscRing<core::ServoSample> ring(8192);
  const RecorderSettings settings;  // the stated cap
  ASSERT_EQ(settings.pendingCap, 8192u);
  Recorder recorder(path, session, ring, settings);
  pushTicks(ring, 0, 500);
  recorder.flush();
  ASSERT_EQ(recorder.stats().samplesWritten, 500u);

  // 60 s at 1 kHz with the file unable to grow, flushed every 100 ms as the thread does; a
  // grasp begins and ends within it, so its events go through the spill too.
  recorder.restrictForTests(1, false);
  std::uint64_t tick = 500;
  for (int flush = 0; flush < 600; ++flush) {
    for (int k = 0; k < 100; ++k, ++tick) {
      core::ServoSample s = sampleAt(tick);
      if (tick == 20000) s.toolEvents = core::kGraspStarted;
      if (tick == 45000) s.toolEvents = core::kGraspEnded;
      push(ring, s);
    }
    recorder.flush();
    const RecorderStats stats = recorder.stats();
    ASSERT_LE(stats.pendingPeak, settings.pendingCap) << "flush " << flush;
    ASSERT_LE(stats.samplesPending - stats.samplesSpilled, settings.pendingCap) << flush;
    ASSERT_EQ(stats.samplesPending, tick - 500) << "flush " << flush;
    ASSERT_EQ(stats.samplesDropped, 0u) << "flush " << flush;
    if (flush == 300) {
      // Spilled, and another open beside the live recorder leaves its spill alone.
      EXPECT_GT(stats.samplesSpilled, 0u);
      EXPECT_TRUE(std::filesystem::exists(spill));
      SessionStore other(path);
      EXPECT_EQ(other.spilledSamplesMergedAtOpen(), 0u);
      EXPECT_TRUE(other.spillErrorAtOpen().empty()) << other.spillErrorAtOpen();
      EXPECT_TRUE(std::filesystem::exists(spill));
      EXPECT_EQ(ticksOf(path, session).rows, 500);
    }
  }
  RecorderStats stats = recorder.stats();
  EXPECT_EQ(stats.errors, 600u);
  EXPECT_NE(stats.lastError.find("full"), std::string::npos) << stats.lastError;
  EXPECT_TRUE(stats.spillError.empty()) << stats.spillError;
  EXPECT_EQ(stats.pendingPeak, settings.pendingCap);  // memory filled to the cap, never past
  // All but what memory holds is in the spill, whole caps of it.
  EXPECT_EQ(stats.samplesSpilled, 60000u / settings.pendingCap * settings.pendingCap);
  EXPECT_EQ(ticksOf(path, session).rows, 500);

  recorder.restrictForTests(0, false);  // room again
  pushTicks(ring, 60500, 100);
  recorder.flush();
  stats = recorder.stats();
  EXPECT_EQ(stats.samplesWritten, 60600u);
  EXPECT_EQ(stats.samplesPending, 0u);
  EXPECT_EQ(stats.samplesSpilled, 0u);
  EXPECT_EQ(stats.errors, 600u);
  EXPECT_FALSE(std::filesystem::exists(spill));
  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, 60600);
  EXPECT_EQ(ticks.distinct, 60600);
  EXPECT_EQ(ticks.lowest, 0);
  EXPECT_EQ(ticks.highest, 60599);
  SessionStore store(path);
  EXPECT_EQ(store.session(session).samples, 60600);
  const std::vector<core::ServoSample> samples = store.samples(session);
  ASSERT_EQ(samples.size(), 60600u);
  for (std::uint64_t k = 0; k < samples.size(); k += 997) expectSampleOfTick(samples[k], k);
  expectSampleOfTick(samples.back(), 60599);
  const std::vector<SessionEvent> events = store.events(session);
  ASSERT_EQ(events.size(), 2u);
  EXPECT_EQ(events[0].kind, "grasp_start");
  EXPECT_EQ(events[0].t_us, std::llround(sampleAt(20000).time_s * 1e6));
  EXPECT_EQ(events[1].kind, "grasp_end");
  EXPECT_EQ(events[1].t_us, std::llround(sampleAt(45000).time_s * 1e6));
}

TEST(Recorder, ASpillThatCannotBeWrittenKeepsTheNewestAndCountsTheDropped) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSessionIn(path);
  core::SpscRing<core::ServoSample> ring(4096);
  RecorderSettings settings;
  settings.pendingCap = 1000;
  settings.batch = 100;
  Recorder recorder(path, session, ring, settings);
  pushTicks(ring, 0, 100);
  recorder.flush();
  // A folder where the spill file is staged (SampleSpill writes "<spill>.new" and renames
  // it): no file can be opened there, by root either.
  const std::string blocker = SampleSpill::pathFor(path, session) + ".new";
  std::filesystem::create_directories(blocker);
  recorder.restrictForTests(1, false);
  for (std::uint64_t first = 100; first < 5100; first += 500) {
    pushTicks(ring, first, 500);
    recorder.flush();
    ASSERT_LE(recorder.stats().pendingPeak, settings.pendingCap);
  }
  RecorderStats stats = recorder.stats();
  EXPECT_NE(stats.lastError.find("full"), std::string::npos) << stats.lastError;
  EXPECT_NE(stats.spillError.find(blocker), std::string::npos) << stats.spillError;
  EXPECT_EQ(stats.samplesSpilled, 0u);
  EXPECT_GT(stats.samplesDropped, 0u);
  EXPECT_EQ(stats.samplesDropped + stats.samplesPending, 5000u);  // every sample accounted for
  EXPECT_LE(stats.samplesPending, settings.pendingCap);
  const std::uint64_t dropped = stats.samplesDropped;

  std::filesystem::remove(blocker);
  recorder.restrictForTests(0, false);
  pushTicks(ring, 5100, 10);
  recorder.stop();
  stats = recorder.stats();
  EXPECT_EQ(stats.samplesPending, 0u);
  EXPECT_EQ(stats.samplesDropped, dropped);
  // The oldest went, the newest stayed: ticks 0..99, then a gap, then all up to 5109.
  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, static_cast<std::int64_t>(5110 - dropped));
  EXPECT_EQ(ticks.highest, 5109);
  RawDb db(path);
  EXPECT_EQ(db.integer("SELECT min(tick) FROM samples WHERE tick >= 100"),
            static_cast<std::int64_t>(100 + dropped));
  // And the session says so: its error events add up to what was dropped.
  SessionStore store(path);
  std::uint64_t told = 0;
  for (const SessionEvent& e : store.events(session)) {
    ASSERT_EQ(e.kind, "error");
    ASSERT_NE(e.detail.find("samples dropped"), std::string::npos) << e.detail;
    told += std::stoull(e.detail);
  }
  EXPECT_EQ(told, dropped);
}

TEST(Recorder, WhatStopCannotWriteIsSpilledAndMergedAtTheNextOpen) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const std::int64_t session = beginSessionIn(path);
  const std::string spill = SampleSpill::pathFor(path, session);
  {
    core::SpscRing<core::ServoSample> ring(4096);
    Recorder recorder(path, session, ring);
    recorder.restrictForTests(0, true);  // this connection may not write
    pushTicks(ring, 0, 300);
    recorder.stop();  // below the cap, but memory dies with the recorder: spilled
    const RecorderStats stats = recorder.stats();
    EXPECT_EQ(stats.samplesPending, 300u);
    EXPECT_EQ(stats.samplesSpilled, 300u);
    EXPECT_EQ(stats.samplesDropped, 0u);
    EXPECT_EQ(ticksOf(path, session).rows, 0);
  }
  ASSERT_TRUE(std::filesystem::exists(spill));
  SessionStore store(path);
  EXPECT_EQ(store.spilledSamplesMergedAtOpen(), 300u);
  EXPECT_FALSE(std::filesystem::exists(spill));
  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, 300);
  EXPECT_EQ(ticks.highest, 299);
}

TEST(Recorder, ASpillLeftByAKilledProcessIsMergedAtTheNextOpen) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The recording process: its session, 500 samples written, then 20,000 with the disk
    // full (two caps spilled, the rest in memory), then SIGKILL mid-session.
    try {
      const std::int64_t session = beginSessionIn(path);
      core::SpscRing<core::ServoSample> ring(4096);
      Recorder recorder(path, session, ring);
      pushTicks(ring, 0, 500);
      recorder.flush();
      recorder.restrictForTests(1, false);
      for (std::uint64_t first = 500; first < 20500; first += 1000) {
        pushTicks(ring, first, 1000);
        recorder.flush();
      }
      if (recorder.stats().samplesSpilled != 16384) _exit(4);
      kill(getpid(), SIGKILL);
    } catch (...) {
    }
    _exit(3);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited with " << WEXITSTATUS(status);
  ASSERT_EQ(WTERMSIG(status), SIGKILL);
  std::int64_t session = 0;
  {
    RawDb db(path);  // a bare connection: no interrupted marking, no merge
    session = db.integer("SELECT id FROM sessions");
    EXPECT_EQ(db.integer("SELECT count(*) FROM samples"), 500);
  }
  const std::string spill = SampleSpill::pathFor(path, session);
  ASSERT_TRUE(std::filesystem::exists(spill));

  SessionStore store(path);
  EXPECT_EQ(store.interruptedAtOpen(), 1);
  EXPECT_EQ(store.spilledSamplesMergedAtOpen(), 16384u);
  EXPECT_TRUE(store.spillErrorAtOpen().empty()) << store.spillErrorAtOpen();
  EXPECT_FALSE(std::filesystem::exists(spill));
  EXPECT_EQ(store.session(session).status, "interrupted");
  EXPECT_EQ(store.session(session).samples, 500 + 16384);
  // What the spill held follows what was written, tick for tick; memory's share died.
  const TickSpan ticks = ticksOf(path, session);
  EXPECT_EQ(ticks.rows, 500 + 16384);
  EXPECT_EQ(ticks.distinct, ticks.rows);
  EXPECT_EQ(ticks.lowest, 0);
  EXPECT_EQ(ticks.highest, 500 + 16384 - 1);
  const std::vector<core::ServoSample> samples = store.samples(session);
  for (std::uint64_t k = 0; k < samples.size(); k += 499) expectSampleOfTick(samples[k], k);
  SessionStore again(path);
  EXPECT_EQ(again.spilledSamplesMergedAtOpen(), 0u);
}

TEST(Recorder, RefusesASessionThatDoesNotExist) {
  TempDir dir;
  const std::string path = dir.file("r.db");
  core::SpscRing<core::ServoSample> ring(16);
  EXPECT_THROW(Recorder(path, 42, ring), LoadError);
}

}  // namespace
}  // namespace palpa::data
