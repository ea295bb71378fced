#pragma once

// Helpers shared by the session store and recorder tests: a scratch folder per test, direct
// SQLite queries (a connection of the test's own, beside the store's), and samples whose
// fields all differ so a round trip shows any column mix-up.
#include <sqlite3.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "palpa/core/servo_sample.h"
#include "palpa/data/session_store.h"

namespace palpa::data::test {

class TempDir {
 public:
  TempDir() {
    static std::atomic<int> counter{0};
    m_path = std::filesystem::temp_directory_path() /
             ("palpa_store_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    std::filesystem::remove_all(m_path);
    std::filesystem::create_directories(m_path);
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(m_path, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string file(const std::string& name) const { return (m_path / name).string(); }

 private:
  std::filesystem::path m_path;
};

// A raw connection, for what the store's API does not show (pragmas, row counts, schema).
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    if (sqlite3_open(path.c_str(), &m_db) != SQLITE_OK) {
      throw std::runtime_error("cannot open " + path);
    }
  }
  ~RawDb() { sqlite3_close(m_db); }
  RawDb(const RawDb&) = delete;
  RawDb& operator=(const RawDb&) = delete;

  void exec(const std::string& sql) {
    char* error = nullptr;
    if (sqlite3_exec(m_db, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error != nullptr ? error : "?";
      sqlite3_free(error);
      throw std::runtime_error(sql + ": " + message);
    }
  }
  // The first column of the first row, as text ("" when there is no row or it is NULL).
  std::string text(const std::string& sql) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(m_db, sql.c_str(), -1, &statement, nullptr) != SQLITE_OK) {
      throw std::runtime_error(sql + ": " + sqlite3_errmsg(m_db));
    }
    std::string out;
    if (sqlite3_step(statement) == SQLITE_ROW && sqlite3_column_text(statement, 0) != nullptr) {
      out = reinterpret_cast<const char*>(sqlite3_column_text(statement, 0));
    }
    sqlite3_finalize(statement);
    return out;
  }
  std::int64_t integer(const std::string& sql) { return std::stoll(text(sql)); }

 private:
  sqlite3* m_db = nullptr;
};

inline SessionStart sessionStart(const std::string& trainee) {
  SessionStart start;
  start.trainee = trainee;
  start.scenario = "lift the lobe";
  start.scenarioJson = R"({"name":"lift the lobe","targets":[{"lift_mm":8.0}]})";
  start.organ = "liver";
  start.organJson = R"({"young_modulus_kPa":5.2,"lattice_mm":4.0})";
  start.device = "scripted: PHANToM Premium 1.5 6-DOF";
  start.appVersion = "0.1.0";
  start.parametersJson = R"({"script":"lift.txt"})";
  return start;
}

// A new session of Ada's in the database at `path`, the store closed again: its id.
inline std::int64_t beginSessionIn(const std::string& path) {
  SessionStore store(path);
  return store.beginSession(sessionStart("Ada"));
}

// Tick k of a made-up trajectory: every double differs and has a full mantissa, so any
// rounding, truncation to float or swapped column shows.
inline core::ServoSample sampleAt(std::uint64_t tick) {
  const double k = static_cast<double>(tick);
  core::ServoSample s;
  s.tick = tick;
  s.time_s = 12.345678901234567 + k * 1e-3;
  for (int i = 0; i < 3; ++i) {
    const double d = static_cast<double>(i);
    s.position_mm[i] = 10.0 / 3.0 * (d + 1.0) + k * 0.0123456789;
    s.force_mN[i] = -123.456789012345 * (d + 1.0) + k / 7.0;
    s.torque_mNmm[i] = 1.0 / (k + d + 3.0);
    s.simForce_mN[i] = s.force_mN[i] * 1.0000001;
    s.simTorque_mNmm[i] = -s.torque_mNmm[i] / 3.0;
  }
  s.orientation[0] = 0.9238795325112867;
  s.orientation[1] = 0.3826834323650898 / (k + 1.0);
  s.orientation[2] = 1e-300 * (k + 1.0);
  s.orientation[3] = 2.2250738585072014e-310;  // subnormal
  s.buttons = static_cast<std::uint32_t>(tick % 2);
  s.tool = static_cast<core::ToolState>(tick % 5);
  s.toolEvents = tick % 3 == 0 ? static_cast<std::uint32_t>(core::kDeviceUnread) : 0u;
  s.safetyEvents = 0;
  s.period_us = 1000.0f + static_cast<float>(tick % 17) * 0.123f;
  s.busy_us = 87.654f;
  s.graspId = tick / 100;
  s.maxStrain = 0.1 * k / 3.0;
  s.cgIterations = static_cast<std::uint32_t>(tick % 97);
  return s;
}

}  // namespace palpa::data::test
