// palpa sync's throughput: SessionUploader::upload of one 30 s session (30,000 samples at
// 1 kHz, one hand) recorded into a station's SQLite store, into a local PostgreSQL server the
// bench starts itself (tests/support/postgres_server.h: Unix socket, fsync off). The issue's
// target: at least 500,000 samples/s. The session is read from the store once, outside the
// timing; each iteration uploads it into an empty database (the tables are truncated between
// iterations, outside the timing too). Args: 0 uploads as the owner, 1 as a palpa_station
// login (what a station does: its rows checked against its sessions once per statement).
// Wall time: most of the work is the server's, in another process.
#include <benchmark/benchmark.h>
#include <libpq-fe.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include "palpa/centre/centre_schema.h"
#include "palpa/centre/centre_source.h"
#include "palpa/centre/sample_block.h"
#include "palpa/centre/session_upload.h"
#include "palpa/centre/station_sync.h"
#include "palpa/data/session_store.h"
#include "postgres_server.h"

namespace palpa::centre {
namespace {

constexpr std::uint64_t kSamples = 30000;  // 30 s at the servo's 1 kHz
constexpr int kStationSessions = 8;        // BM_SyncStation's station
constexpr const char* kDatabase = "bench";
constexpr const char* kStationLogin = "bench_station";

// A grasp in progress, as recorder_bench's: every double has a full mantissa, as a real
// recording's do (short decimals would flatter the text COPY).
core::ServoSample sampleAt(std::uint64_t tick) {
  const double t = static_cast<double>(tick) * 1e-3;
  core::ServoSample s;
  s.tick = tick;
  s.time_s = t;
  for (int i = 0; i < 3; ++i) {
    const double phase = t + 2.0 * static_cast<double>(i);
    s.position_mm[i] = 30.0 * std::sin(phase);
    s.force_mN[i] = 800.0 * std::cos(phase);
    s.torque_mNmm[i] = 50.0 * std::sin(3.0 * phase);
    s.simForce_mN[i] = 1.01 * s.force_mN[i];
    s.simTorque_mNmm[i] = 1.01 * s.torque_mNmm[i];
    s.contact_mm[i] = 0.5 * s.position_mm[i];
  }
  s.orientation[0] = std::cos(0.5 * t);
  s.orientation[3] = std::sin(0.5 * t);
  s.buttons = 1;
  s.tool = core::ToolState::Grasping;
  s.period_us = 1000.0f + static_cast<float>(tick % 7);
  s.busy_us = 120.0f + static_cast<float>(tick % 11);
  s.graspId = 1 + tick / 5000;
  s.maxStrain = 0.05 + 0.01 * std::sin(t);
  s.cgIterations = static_cast<std::uint32_t>(8 + tick % 13);
  s.grip_mN = 900.0 + 100.0 * std::sin(2.0 * t);
  s.damage = 1e-4 * t;
  s.hand = 0;
  return s;
}

void exec(PGconn* conn, const std::string& sql) {
  PGresult* r = PQexec(conn, sql.c_str());
  const ExecStatusType status = PQresultStatus(r);
  const std::string message = PQresultErrorMessage(r);
  PQclear(r);
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    throw std::runtime_error(sql + ": " + message);
  }
}

// The server, its database and the session, made once for every benchmark of the run.
struct Fixture {
  Fixture() {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    {
      data::SessionStore store(stationPath());
      data::SessionStart start;
      start.trainee = "bench";
      start.organ = "liver";
      start.organJson = R"({"young_modulus_kPa":5.2})";
      start.device = "scripted";
      start.appVersion = "bench";
      std::int64_t id = 0;
      for (int n = 0; n < kStationSessions; ++n) {
        id = store.beginSession(start);
        std::vector<core::ServoSample> batch;
        for (std::uint64_t k = 0; k < kSamples; ++k) {
          batch.push_back(sampleAt(k));
          if (batch.size() == 1000 || k + 1 == kSamples) {
            store.appendSamples(id, batch);
            batch.clear();
          }
        }
        const data::SessionEvent events[] = {{1000, "grasp_start", "grasp 1"},
                                             {29000000, "grasp_end", "grasp 1"}};
        store.addEvents(id, events);
        store.endSession(id, "completed");
      }
      session.info = store.session(id);
      samples = store.samples(id);
      session.sampleCount = samples.size();
      session.samples = feedOf(samples);
      session.events = store.events(id);
      session.metrics = store.metrics(id);
      session.breakdownJson = store.breakdown(id);
    }
    PGconn* admin = PQconnectdb(server.url().c_str());
    exec(admin, std::string("CREATE DATABASE ") + kDatabase);
    PQfinish(admin);
    CentreDb(server.url(kDatabase)).migrate();
    owner = PQconnectdb(server.url(kDatabase).c_str());
    exec(owner, std::string("CREATE ROLE ") + kStationLogin + " LOGIN IN ROLE palpa_station");
    exec(owner, "INSERT INTO stations (id) VALUES ('" + session.info.station + "')");
    exec(owner, std::string("INSERT INTO station_logins (login, station_id) VALUES ('") +
                    kStationLogin + "', '" + session.info.station + "')");
  }
  ~Fixture() {
    PQfinish(owner);
    std::filesystem::remove_all(dir);
  }

  // A station's database of kStationSessions such sessions, kept for the run.
  std::string stationPath() const { return (dir / "station.db").string(); }

  // The bytes sample_blocks takes on disk, with its TOAST table and indexes.
  double sampleBytes() const {
    PGresult* r = PQexec(owner, "SELECT pg_total_relation_size('sample_blocks')");
    const double bytes =
        PQresultStatus(r) == PGRES_TUPLES_OK ? std::atof(PQgetvalue(r, 0, 0)) : 0.0;
    PQclear(r);
    return bytes;
  }

  // Empties the session tables (the stations and logins stay): the next upload is a first one.
  void clear() { exec(owner, "TRUNCATE sessions, sample_blocks, events, metrics, trainees"); }

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("palpa_centre_bench_" + std::to_string(getpid()));
  test::PostgresServer server;
  std::vector<core::ServoSample> samples;  // the session's, in memory
  SessionUpload session;
  PGconn* owner = nullptr;
};

// The fixture, or null (the run's benchmarks skipped with the reason) if it could not be made:
// an exception out of a benchmark would end the process without stopping the server.
Fixture* fixture(benchmark::State& state) {
  static std::string error;
  static std::unique_ptr<Fixture> f = [] {
    try {
      return std::make_unique<Fixture>();
    } catch (const std::exception& e) {
      error = e.what();
      return std::unique_ptr<Fixture>();
    }
  }();
  if (f == nullptr) state.SkipWithError(error.c_str());
  return f.get();
}

void BM_UploadSession(benchmark::State& state) {
  Fixture* fixturePtr = fixture(state);
  if (fixturePtr == nullptr) return;
  Fixture& f = *fixturePtr;
  const bool asStation = state.range(0) == 1;
  std::int64_t uploaded = 0;
  double diskBytes = 0.0;
  try {
    f.clear();
    SessionUploader uploader(asStation ? f.server.url(kDatabase, kStationLogin)
                                       : f.server.url(kDatabase));
    for (auto _ : state) {
      if (uploader.upload(f.session) != UploadStatus::Sent) {
        state.SkipWithError("the session was already there");
        break;
      }
      uploaded += static_cast<std::int64_t>(f.samples.size());
      state.PauseTiming();
      diskBytes = f.sampleBytes();
      f.clear();
      state.ResumeTiming();
    }
  } catch (const std::exception& e) {
    // Reported in the bench's output, so a failing upload is seen, not a crash.
    state.SkipWithError(e.what());
    return;
  }
  state.SetLabel(asStation ? "as a palpa_station login" : "as the owner");
  state.SetItemsProcessed(uploaded);
  // What the centre's disk holds a sample in: the blocks, their out-of-line arrays and the key.
  state.counters["disk_bytes_per_sample"] = diskBytes / static_cast<double>(f.samples.size());
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(uploaded), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_UploadSession)
    ->ArgName("station")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// palpa sync of a whole station (kStationSessions sessions of 30 s) as the owner, over 1 or 2
// connections at once: each session one transaction, the sessions side by side; everything
// counted, the station's SQLite reads included.
void BM_SyncStation(benchmark::State& state) {
  Fixture* fixturePtr = fixture(state);
  if (fixturePtr == nullptr) return;
  Fixture& f = *fixturePtr;
  const int connections = static_cast<int>(state.range(0));
  std::uint64_t sent = 0;
  try {
    f.clear();
    for (auto _ : state) {
      const SyncReport r = syncStation(f.stationPath(), f.server.url(kDatabase), connections);
      if (r.sent != kStationSessions) {
        state.SkipWithError("not every session was sent");
        break;
      }
      sent += r.samples;
      state.PauseTiming();
      f.clear();
      state.ResumeTiming();
    }
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(sent), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SyncStation)
    ->ArgName("connections")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Reading one such session's samples back from the centre, as review and rescoring do
// (CentreSource::samples): the server's blocks, unpacked and in order, into ServoSamples.
void BM_ReadSession(benchmark::State& state) {
  Fixture* fixturePtr = fixture(state);
  if (fixturePtr == nullptr) return;
  Fixture& f = *fixturePtr;
  std::int64_t read = 0;
  try {
    f.clear();
    SessionUploader(f.server.url(kDatabase)).upload(f.session);
    const CentreSource centre(f.server.url(kDatabase));
    const std::int64_t id = centre.findSession(f.session.info.uuid);
    for (auto _ : state) {
      const std::vector<core::ServoSample> samples = centre.samples(id);
      if (samples.size() != f.samples.size()) {
        state.SkipWithError("not every sample was read back");
        break;
      }
      read += static_cast<std::int64_t>(samples.size());
    }
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(read), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReadSession)->UseRealTime()->Unit(benchmark::kMillisecond);

// The upload's own side alone: the binary COPY rows of the session's samples, as
// appendSampleBlock writes them, without sending them. What the client costs of the figure above.
void BM_FormatSamples(benchmark::State& state) {
  Fixture* fixturePtr = fixture(state);
  if (fixturePtr == nullptr) return;
  const Fixture& f = *fixturePtr;
  std::string text;
  std::array<unsigned char, 16> uuid{};
  parseUuid(f.session.info.uuid, uuid);
  SampleBlockScratch scratch;
  const std::span<const core::ServoSample> all(f.samples);
  for (auto _ : state) {
    text.clear();
    for (std::size_t first = 0; first < all.size(); first += kSamplesPerBlock) {
      const std::size_t n = std::min<std::size_t>(kSamplesPerBlock, all.size() - first);
      appendSampleBlock(text, uuid, static_cast<int>(first / kSamplesPerBlock),
                        all.subspan(first, n), scratch);
    }
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(f.samples.size()),
      benchmark::Counter::kIsRate);
  state.counters["bytes_per_sample"] =
      static_cast<double>(text.size()) / static_cast<double>(f.samples.size());
}
BENCHMARK(BM_FormatSamples)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace palpa::centre

BENCHMARK_MAIN();
