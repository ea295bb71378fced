// `palpa score`, `sessions`, `trainees`, `report` and `samples` end to end: every tick recorded,
// replay reproducing the recorded forces exactly (of a live session too), a kill -9 in
// mid-session, names stored verbatim, rescoring, and the exports.
#include <gtest/gtest.h>

#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>
#include <algorithm>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "palpa_process.h"

namespace palpa::test {
namespace {

using nlohmann::json;
class ScoreCommand : public CommandTest {
 protected:
  // sphere_retract on the paper's model, cheap enough to keep 1 kHz on a loaded machine and
  // under ASan, without its scripts (the test gives its own).
  std::string paperSphereScenario() const {
    std::ifstream builtIn(std::string(PALPA_SOURCE_DIR) + "/data/scenarios/sphere_retract.json");
    json doc = json::parse(builtIn);
    doc["model"] = "paper";
    doc.erase("script");
    doc.erase("rough_script");
    return write("sphere_retract_paper.json", doc.dump());
  }
};

// One value from the database, by the sqlite3 C API, as anyone could query it.
std::string query(const std::string& db, const std::string& sql) {
  sqlite3* handle = nullptr;
  std::string out;
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(handle, sql.c_str(), -1, &stmt, nullptr) == SQLITE_OK &&
        sqlite3_step(stmt) == SQLITE_ROW && sqlite3_column_text(stmt, 0) != nullptr) {
      out = reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0));
    }
    sqlite3_finalize(stmt);
  }
  sqlite3_close(handle);
  return out;
}

long long count(const std::string& db, const std::string& sql) {
  const std::string v = query(db, sql);
  return v.empty() ? -1 : std::stoll(v);
}

// Runs a statement that changes the database, as an older build's rows would be; false (and
// the test fails) when SQLite refuses it.
bool change(const std::string& db, const std::string& sql) {
  sqlite3* handle = nullptr;
  char* error = nullptr;
  const bool ok = sqlite3_open(db.c_str(), &handle) == SQLITE_OK &&
                  sqlite3_exec(handle, sql.c_str(), nullptr, nullptr, &error) == SQLITE_OK;
  EXPECT_TRUE(ok) << sql << ": " << (error != nullptr ? error : sqlite3_errmsg(handle));
  sqlite3_free(error);
  sqlite3_close(handle);
  return ok;
}

// The sphere's top grasped and pulled 60 mm, three times the task: it tears under the jaws.
const char* const kTearingPull = R"({"start": {"position_mm": [0, 0, 65]},
    "steps": [{"grasp_at_mm": [0, 0, 46], "approach_s": 0.5},
    {"move_mm": [0, 0, 60], "over_s": 1.5}, {"hold_s": 0.3}, {"release": true},
    {"hold_s": 0.5}]})";

TEST_F(ScoreCommand, RecordsEveryTickAndScoresTheSession) {
  const std::string db = path("s.db");
  const Result r = run("score --scenario sphere_retract --trainee alice --db " + db + " --json " +
                       path("score.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("score "), std::string::npos) << r.output;
  const json doc = readJson(path("score.json"));
  const long long ticks = doc["ticks"];
  EXPECT_GT(ticks, 1000);
  // No loss: one row per tick, contiguous.
  EXPECT_EQ(doc["samples"], ticks);
  EXPECT_EQ(count(db, "SELECT count(*) FROM samples"), ticks);
  EXPECT_EQ(count(db, "SELECT max(tick) + 1 FROM samples"), ticks);
  const double score = doc["score"]["total"];
  EXPECT_GE(score, 0.0);
  EXPECT_LE(score, 100.0);
  // The scripted run achieves the task.
  EXPECT_GE(doc["metrics"]["task_progress"]["value"].get<double>(), 0.95);
  EXPECT_EQ(query(db, "SELECT status FROM sessions"), "completed");
  EXPECT_EQ(query(db, "PRAGMA integrity_check"), "ok");
  EXPECT_EQ(query(db, "PRAGMA journal_mode"), "wal");
  EXPECT_GE(count(db, "SELECT count(*) FROM events WHERE kind = 'grasp_start'"), 1);

  const Result list = run("sessions --db " + db + " --json " + path("sessions.json"));
  ASSERT_EQ(list.exitCode, 0) << list.output;
  const json sessions = readJson(path("sessions.json"));
  ASSERT_EQ(sessions.size(), 1u);
  EXPECT_EQ(sessions[0]["trainee"], "alice");
  EXPECT_EQ(sessions[0]["scenario"], "sphere_retract");
  EXPECT_NEAR(sessions[0]["score"].get<double>(), score, 1e-9);
}

// `palpa samples` dumps every recorded column, by the one description, as CSV and JSON: here
// the solver's CG iterations, filled in by the servo loop, recorded, read back and dumped.
TEST_F(ScoreCommand, SamplesDumpEveryColumnWithTheSolversIterations) {
  const std::string db = path("s.db");
  const Result r = run("score --scenario sphere_retract --trainee alice --db " + db);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const long long ticks = count(db, "SELECT count(*) FROM samples");
  const long long held =
      count(db, "SELECT count(*) FROM samples WHERE tool_state = 2 AND cg_iterations > 0");
  EXPECT_GT(held, 1000);  // grasping ticks that ran the solver
  EXPECT_EQ(count(db, "SELECT count(*) FROM samples WHERE tool_state = 0 AND cg_iterations > 0"),
            0);
  const Result dump =
      run("samples 1 --db " + db + " --csv " + path("s.csv") + " --json " + path("s.json"));
  ASSERT_EQ(dump.exitCode, 0) << dump.output;

  std::ifstream csv(path("s.csv"));
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("tick,tool,t_s,x_mm,y_mm,z_mm,qw,", 0), 0u) << header;
  EXPECT_NE(header.find(",grasp_id,cg_iterations"), std::string::npos) << header;
  // The field of the cg_iterations column, by its place in the header.
  auto field = [](const std::string& row, std::size_t index) {
    std::size_t begin = 0;
    for (std::size_t k = 0; k < index; ++k) begin = row.find(',', begin) + 1;
    return row.substr(begin, row.find(',', begin) - begin);
  };
  const std::string before = header.substr(0, header.find(",cg_iterations"));
  const std::size_t column =
      static_cast<std::size_t>(std::count(before.begin(), before.end(), ',')) + 1;
  long long rows = 0, iterations = 0;
  while (std::getline(csv, line)) {
    ++rows;
    iterations += std::stoll(field(line, column));
  }
  EXPECT_EQ(rows, ticks);
  EXPECT_EQ(iterations, count(db, "SELECT sum(cg_iterations) FROM samples"));

  const json doc = readJson(path("s.json"));
  EXPECT_EQ(doc["session"], 1);
  EXPECT_EQ(doc["units"]["fx_mN"], "mN");
  EXPECT_EQ(doc["units"]["t_s"], "s");
  ASSERT_EQ(doc["samples"].size(), static_cast<std::size_t>(ticks));
  const long long tick = count(db, "SELECT min(tick) FROM samples WHERE cg_iterations > 0");
  const json& s = doc["samples"][static_cast<std::size_t>(tick)];
  EXPECT_EQ(s["tick"], tick);
  EXPECT_EQ(s["cg_iterations"].get<long long>(),
            count(db, "SELECT cg_iterations FROM samples WHERE tick = " + std::to_string(tick)));
  EXPECT_EQ(s["fz_mN"].get<double>(),
            std::stod(query(db, "SELECT printf('%.17g', fz_mN) FROM samples WHERE tick = " +
                                    std::to_string(tick))));

  const Result missing = run("samples 99 --db " + db);
  EXPECT_NE(missing.exitCode, 0);
  EXPECT_NE(missing.output.find(db), std::string::npos) << missing.output;
}

// Every built-in scenario ships a careful script (slow, eased, under the safe force) and a
// rough one (fast, overshooting, held over it); with the tissue's forces the rubric puts the
// careful run at least 20 points above the rough one, which tears the tissue or does the whole
// task over the safe force.
TEST_F(ScoreCommand, EveryScenariosCarefulRunScoresTwentyPointsAboveItsRoughOne) {
  for (const char* scenario :
       {"sphere_retract", "liver_retract", "liver_twist", "liver_pull_twist", "kidney_probe"}) {
    json runs[2];
    for (const bool rough : {false, true}) {
      const std::string out = path(std::string(scenario) + (rough ? "_rough" : "") + ".json");
      const Result r = run("score --scenario " + std::string(scenario) + " --trainee t --quiet" +
                           (rough ? " --rough" : "") + " --db " + path("s.db") + " --json " + out);
      ASSERT_EQ(r.exitCode, 0) << scenario << r.output;
      runs[rough] = readJson(out);
    }
    const json& careful = runs[0];
    const json& rough = runs[1];
    EXPECT_EQ(careful["score"]["completion"].get<double>(), 1.0) << scenario;
    EXPECT_EQ(careful["metrics"]["tear_count"]["value"].get<double>(), 0.0) << scenario;
    const double safe_N = 2.0;
    EXPECT_LT(careful["metrics"]["peak_force_N"]["value"].get<double>(), safe_N) << scenario;
    // The rough run either tears the tissue (its jaws let go, the task fails) or does the
    // whole task held over the safe force.
    if (rough["metrics"]["tear_count"]["value"].get<double>() == 0.0) {
      EXPECT_EQ(rough["score"]["completion"].get<double>(), 1.0) << scenario;
      EXPECT_GT(rough["metrics"]["peak_force_N"]["value"].get<double>(), safe_N) << scenario;
    }
    EXPECT_GE(careful["score"]["total"].get<double>(), rough["score"]["total"].get<double>() + 20.0)
        << scenario;
  }
}

// A run that tears the tissue (the sphere's top pulled 60 mm, three times the task) scores
// lower than the careful one: its damage item scores 0, the careful one's 1, and the tear is
// recorded with where the jaws held and its severity. It needs the jaws' mechanics (slip,
// crush and tear in the tools); until they set the events it skips.
TEST_F(ScoreCommand, ARunThatCrushesOrTearsScoresLowerThanACarefulOne) {
  const std::string db = path("d.db");
  const std::string script = write("tear.json", kTearingPull);
  const Result careful = run("score --scenario sphere_retract --trainee c --quiet --db " + db +
                             " --json " + path("careful.json"));
  ASSERT_EQ(careful.exitCode, 0) << careful.output;
  const Result rough = run("score --scenario sphere_retract --trainee r --quiet --script " +
                           script + " --db " + db + " --json " + path("torn.json"));
  ASSERT_EQ(rough.exitCode, 0) << rough.output;
  const long long damage =
      count(db, "SELECT count(*) FROM events WHERE session_id = 2 AND kind IN ('crush', 'tear')");
  ASSERT_GT(damage, 0) << "the 60 mm pull recorded no crush nor tear";
  const json c = readJson(path("careful.json"));
  const json t = readJson(path("torn.json"));
  auto damageItem = [](const json& doc) {
    for (const json& item : doc["score"]["items"]) {
      if (item["name"] == "damage") return item;
    }
    return json();
  };
  EXPECT_EQ(c["metrics"]["tear_count"]["value"].get<double>(), 0.0);
  EXPECT_EQ(c["metrics"]["crush_count"]["value"].get<double>(), 0.0);
  EXPECT_EQ(damageItem(c)["subscore"].get<double>(), 1.0);
  const double tears = t["metrics"]["tear_count"]["value"].get<double>();
  const double crushes = t["metrics"]["crush_count"]["value"].get<double>();
  EXPECT_EQ(tears + crushes, static_cast<double>(damage));
  EXPECT_GE(t["metrics"]["max_damage"]["value"].get<double>(), 1.0);
  if (tears > 0.0) {
    EXPECT_EQ(damageItem(t)["subscore"].get<double>(), 0.0);
  } else {
    EXPECT_LT(damageItem(t)["subscore"].get<double>(), 1.0);
  }
  EXPECT_LT(damageItem(t)["points"].get<double>(), damageItem(c)["points"].get<double>());
  EXPECT_LT(t["score"]["total"].get<double>(), c["score"]["total"].get<double>());
  // Where and how bad, as the events say it.
  const std::string detail = query(
      db, "SELECT detail FROM events WHERE session_id = 2 AND kind IN ('crush', 'tear') LIMIT 1");
  unsigned long long grasp = 0;
  double x = 0, y = 0, z = 0, severity = 0;
  ASSERT_EQ(std::sscanf(detail.c_str(), "grasp %llu at (%lf, %lf, %lf) mm severity %lf", &grasp, &x,
                        &y, &z, &severity),
            5)
      << detail;
  EXPECT_GE(severity, 1.0);
  EXPECT_GT(z, 40.0);  // above the sphere's top at 45 mm, pulled up: where the jaws held
}

// A session recorded before the jaws (schema < 4: its samples carry no grip) replays as it ran
// then, when the jaws held with an infinite grip and never slipped, crushed nor tore; a
// session with its grip replays its tear on the tick it was recorded. The pull is the one that
// tears the sphere's top (60 mm); its grip cleared as a version 3 session's reads.
TEST_F(ScoreCommand, ASessionWithoutItsGripReplaysWithTheJawsOfItsTime) {
  const std::string db = path("old.db");
  const std::string script = write("tear.json", kTearingPull);
  ASSERT_EQ(
      run("score --scenario sphere_retract --trainee t --quiet --script " + script + " --db " + db)
          .exitCode,
      0);
  // The ticks of a session's slips, crushes and tears (tool_events bits 9, 10, 11).
  auto damageTicks = [&](int session) {
    return query(db,
                 "SELECT group_concat(tick) FROM (SELECT tick FROM samples WHERE "
                 "session_id = " +
                     std::to_string(session) + " AND (tool_events & 3584) != 0 ORDER BY tick)");
  };
  const std::string torn = damageTicks(1);
  ASSERT_FALSE(torn.empty()) << "the 60 mm pull did not tear";
  ASSERT_EQ(count(db, "SELECT count(*) FROM events WHERE session_id = 1 AND kind = 'tear'"), 1);

  // With its grip: the same tear on the same tick, the same score.
  ASSERT_EQ(run("score --replay 1 --trainee t --quiet --db " + db).exitCode, 0);
  EXPECT_EQ(damageTicks(2), torn);
  EXPECT_EQ(query(db, "SELECT score FROM sessions WHERE id = 2"),
            query(db, "SELECT score FROM sessions WHERE id = 1"));

  // Without: the jaws hold through the whole pull and let go when the button does.
  ASSERT_TRUE(change(db, "UPDATE samples SET grip_mN = NULL WHERE session_id = 1"));
  const Result old =
      run("score --replay 1 --trainee t --quiet --db " + db + " --json " + path("old.json"));
  ASSERT_EQ(old.exitCode, 0) << old.output;
  EXPECT_EQ(damageTicks(3), "");
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM events WHERE session_id = 3 AND kind IN ('slip', "
                  "'crush', 'tear')"),
            0);
  const json doc = readJson(path("old.json"));
  EXPECT_EQ(doc["metrics"]["tear_count"]["value"].get<double>(), 0.0);
  EXPECT_EQ(doc["metrics"]["crush_count"]["value"].get<double>(), 0.0);
  // One grasp, held until the script lets go (1.8 s after the tear's grasp began), at an
  // infinite grip (SQLite keeps it as Inf) and 0 mN open, never NaN (NULL).
  EXPECT_EQ(count(db, "SELECT count(*) FROM events WHERE session_id = 3 AND kind = 'grasp_start'"),
            1);
  EXPECT_GT(count(db, "SELECT count(*) FROM samples WHERE session_id = 3 AND tool_state = 2"),
            1700);
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM samples WHERE session_id = 3 AND tool_state = 2 AND "
                  "NOT grip_mN > 1e308"),
            0);
  EXPECT_EQ(count(db, "SELECT count(*) FROM samples WHERE session_id = 3 AND grip_mN IS NULL"), 0);
  // Not failed by a tear, so it scores above the torn run; a rescore from its samples and a
  // replay of the replay (its grip infinite: no grip recorded either) keep that score.
  const double score = std::stod(query(db, "SELECT score FROM sessions WHERE id = 3"));
  EXPECT_GT(score, std::stod(query(db, "SELECT score FROM sessions WHERE id = 1")) + 10.0);
  ASSERT_EQ(run("score --replay 3 --trainee t --quiet --db " + db).exitCode, 0);
  EXPECT_EQ(damageTicks(4), "");
  EXPECT_EQ(std::stod(query(db, "SELECT score FROM sessions WHERE id = 4")), score);
  ASSERT_EQ(run("score --all --db " + db).exitCode, 0);
  EXPECT_EQ(std::stod(query(db, "SELECT score FROM sessions WHERE id = 3")), score);
}

TEST_F(ScoreCommand, ASessionThatNeverTouchesTheOrganScoresZero) {
  // The tool waved above the sphere (top at 45 mm) and never grasped: only work done counts,
  // so nothing scores, although the force never exceeded the safe force.
  const std::string db = path("air.db");
  const std::string script = write("air.json", R"({"start": {"position_mm": [0, 0, 85]},
    "steps": [{"move_mm": [0, 0, -25], "over_s": 1.0}, {"move_mm": [24, 0, 0], "over_s": 1.0},
    {"hold_s": 0.2}]})");
  const Result r = run("score --scenario sphere_retract --trainee zoe --script " + script +
                       " --db " + db + " --json " + path("air_score.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("x done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("never above 2 N (x 0: none of the task done)"), std::string::npos)
      << r.output;
  const json doc = readJson(path("air_score.json"));
  EXPECT_EQ(doc["metrics"]["task_progress"]["value"].get<double>(), 0.0);
  EXPECT_EQ(doc["score"]["total"].get<double>(), 0.0);
  EXPECT_EQ(doc["score"]["completion"].get<double>(), 0.0);
  for (const json& item : doc["score"]["items"]) {
    EXPECT_EQ(item["points"].get<double>(), 0.0) << item["name"];
  }
  EXPECT_EQ(doc["score"]["items"][1]["name"], "force");
  EXPECT_NEAR(doc["score"]["items"][1]["raw_points"].get<double>(), 25.0, 1e-12);
  EXPECT_EQ(std::stod(query(db, "SELECT score FROM sessions")), 0.0);
}

TEST_F(ScoreCommand, ReplayReproducesTheRecordedForcesExactly) {
  const std::string db = path("r.db");
  ASSERT_EQ(run("score --scenario sphere_retract --trainee bob --quiet --db " + db).exitCode, 0);
  const Result replay = run("score --replay 1 --trainee bob --quiet --db " + db);
  ASSERT_EQ(replay.exitCode, 0) << replay.output;
  const long long n = count(db, "SELECT count(*) FROM samples WHERE session_id = 1");
  EXPECT_GT(n, 1000);
  EXPECT_EQ(count(db, "SELECT count(*) FROM samples WHERE session_id = 2"), n);
  // Bit for bit, tick by tick; and not zeros against zeros.
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM samples a JOIN samples b ON a.tick = b.tick "
                  "WHERE a.session_id = 1 AND b.session_id = 2 AND a.fx_mN = b.fx_mN AND "
                  "a.fy_mN = b.fy_mN AND a.fz_mN = b.fz_mN AND a.tz_mNmm = b.tz_mNmm"),
            n);
  EXPECT_GT(std::stod(query(db, "SELECT max(abs(fz_mN)) FROM samples WHERE session_id = 2")),
            100.0);
  EXPECT_EQ(query(db, "SELECT score FROM sessions WHERE id = 1"),
            query(db, "SELECT score FROM sessions WHERE id = 2"));
}

TEST_F(ScoreCommand, ReplayOfALiveSessionReproducesItsForcesExactly) {
  const std::string db = path("live.db");
  // Three grasps of the sphere, paced at wall-clock 1 kHz with the lattices built beside the
  // loop.
  const std::string scenarioFile = paperSphereScenario();
  const std::string script = write("three.json", R"({"start": {"position_mm": [0, 0, 60]},
    "steps": [{"grasp_at_mm": [0, 0, 46], "approach_s": 0.2}, {"move_mm": [0, 0, 8],
    "over_s": 0.5}, {"release": true}, {"hold_s": 0.3},
    {"grasp_at_mm": [5, 0, 46], "approach_s": 0.2}, {"move_mm": [2, 0, 6], "over_s": 0.5},
    {"twist_deg": 20, "axis": [0, 0, 1], "over_s": 0.3}, {"release": true}, {"hold_s": 0.3},
    {"grasp_at_mm": [0, 5, 46], "approach_s": 0.2}, {"move_mm": [0, 0, 8], "over_s": 0.5},
    {"release": true}, {"hold_s": 0.3}]})");
  const Result live = run("score --scenario " + scenarioFile + " --script " + script +
                          " --realtime --trainee bob --quiet --db " + db);
  ASSERT_EQ(live.exitCode, 0) << live.output;
  const Result replay = run("score --replay 1 --trainee bob --quiet --db " + db);
  ASSERT_EQ(replay.exitCode, 0) << replay.output;
  const long long n = count(db, "SELECT count(*) FROM samples WHERE session_id = 1");
  EXPECT_GT(n, 3200);  // 3.3 s
  EXPECT_EQ(count(db, "SELECT count(*) FROM samples WHERE session_id = 2"), n);
  // Live: three grasps, each handed over after ticks spent building (tool_state 1).
  EXPECT_EQ(count(db, "SELECT count(*) FROM events WHERE session_id = 1 AND kind = 'grasp_start'"),
            3);
  EXPECT_GE(count(db, "SELECT count(*) FROM samples WHERE session_id = 1 AND tool_state = 1"), 3);
  // Every tick's force and torque, bit for bit; and not zeros against zeros.
  EXPECT_EQ(count(db,
                  "SELECT count(*) FROM samples a JOIN samples b ON a.tick = b.tick "
                  "WHERE a.session_id = 1 AND b.session_id = 2 AND a.fx_mN = b.fx_mN AND "
                  "a.fy_mN = b.fy_mN AND a.fz_mN = b.fz_mN AND a.tx_mNmm = b.tx_mNmm AND "
                  "a.ty_mNmm = b.ty_mNmm AND a.tz_mNmm = b.tz_mNmm AND "
                  "a.tool_state = b.tool_state AND a.grasp_id = b.grasp_id"),
            n);
  EXPECT_GT(std::stod(query(db, "SELECT max(abs(fz_mN)) FROM samples WHERE session_id = 2")),
            100.0);
  EXPECT_GT(std::stod(query(db, "SELECT max(abs(tz_mNmm)) FROM samples WHERE session_id = 2")),
            1.0);
}

TEST_F(ScoreCommand, KillNineLosesAtMostTheLastQuarterSecond) {
  const std::string db = path("k.db");
  // 6 s of holding a grasp on the sphere, paced at wall-clock 1 kHz: this checks the recorder.
  const std::string scenarioFile = paperSphereScenario();
  const std::string script = write("hold.json", R"({"start": {"position_mm": [0, 0, 60]},
    "steps": [{"grasp_at_mm": [0, 0, 46], "approach_s": 0.2}, {"move_mm": [0, 0, 10],
    "over_s": 1.0}, {"hold_s": 5.0}, {"release": true}]})");
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    dup2(out[1], STDOUT_FILENO);
    close(out[0]);
    execl(PALPA_BINARY, PALPA_BINARY, "score", "--scenario", scenarioFile.c_str(), "--trainee",
          "carol", "--realtime", "--script", script.c_str(), "--db", db.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  // The child prints "session N: ..." when its loop is about to start.
  std::string line;
  char c;
  while (read(out[0], &c, 1) == 1 && c != '\n') line += c;
  const auto started = std::chrono::steady_clock::now();
  ASSERT_EQ(line.rfind("session 1:", 0), 0u) << line;
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ASSERT_EQ(kill(child, SIGKILL), 0);
  const double ran_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  int status = 0;
  waitpid(child, &status, 0);
  close(out[0]);
  ASSERT_TRUE(WIFSIGNALED(status));

  EXPECT_EQ(query(db, "PRAGMA integrity_check"), "ok");
  const long long n = count(db, "SELECT count(*) FROM samples");
  EXPECT_EQ(count(db, "SELECT max(tick) + 1 FROM samples"), n);  // no gap
  // Recorded up to within 250 ms of the kill; a further 150 ms for the ticks the machine's
  // stalls skip and for the loop's start after the line was printed.
  const double last_s = std::stod(query(db, "SELECT max(t_s) FROM samples"));
  EXPECT_GE(last_s, ran_s - 0.25 - 0.15) << n << " samples over " << ran_s << " s";
  EXPECT_EQ(query(db, "SELECT status FROM sessions"), "running");

  // The next start marks it interrupted; it stays reviewable and can be scored.
  const Result list = run("sessions --db " + db + " --json " + path("sessions.json"));
  ASSERT_EQ(list.exitCode, 0) << list.output;
  EXPECT_EQ(readJson(path("sessions.json"))[0]["status"], "interrupted");
  EXPECT_EQ(count(db, "SELECT count(*) FROM samples"), n);
  const Result all = run("score --all --db " + db);
  ASSERT_EQ(all.exitCode, 0) << all.output;
  EXPECT_FALSE(query(db, "SELECT score FROM sessions WHERE id = 1").empty());
}

TEST_F(ScoreCommand, ATraineeNameLikeAnInjectionIsStoredVerbatim) {
  const std::string db = path("i.db");
  const std::string name = "Robert'); DROP TABLE sessions;--";
  ASSERT_EQ(
      run("score --scenario sphere_retract --quiet --db " + db + " --trainee \"" + name + "\"")
          .exitCode,
      0);
  ASSERT_EQ(run("trainees --db " + db + " --json " + path("t.json")).exitCode, 0);
  EXPECT_EQ(readJson(path("t.json"))[0]["name"], name);
  EXPECT_EQ(count(db, "SELECT count(*) FROM sessions"), 1);
}

TEST_F(ScoreCommand, ReportFollowsATraineeAcrossSessions) {
  const std::string db = path("p.db");
  for (int k = 0; k < 2; ++k) {
    ASSERT_EQ(run("score --scenario sphere_retract --trainee dana --quiet --db " + db).exitCode, 0);
  }
  const Result r = run("report --trainee dana --db " + db + " --json " + path("r.json") +
                       " --csv " + path("r.csv"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json doc = readJson(path("r.json"));
  ASSERT_EQ(doc["sessions"].size(), 2u);
  EXPECT_EQ(doc["first_score"], doc["last_score"]);  // the same script scores the same
  std::ifstream csv(path("r.csv"));
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("session,started,scenario,organ,status,score,task_progress", 0), 0u);
  int rows = 0;
  while (std::getline(csv, row)) ++rows;
  EXPECT_EQ(rows, 2);
  EXPECT_EQ(run("report --trainee nobody --db " + db).exitCode, 1);
}

TEST_F(ScoreCommand, TheDefaultDatabaseIsInTheUsersDataFolder) {
  const std::string home = path("xdg");
  const Result r =
      runPalpa("score --scenario sphere_retract --trainee eve --quiet", "XDG_DATA_HOME=" + home);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(count(home + "/palpa/palpa.db", "SELECT count(*) FROM sessions"), 1);
}

TEST_F(ScoreCommand, BadInputFailsWithAClearMessage) {
  const std::string db = path("b.db");
  const Result unknown = run("score --scenario no_such --trainee x --db " + db);
  EXPECT_EQ(unknown.exitCode, 2);
  EXPECT_NE(unknown.output.find("no_such"), std::string::npos) << unknown.output;
  const Result replay = run("score --replay 99 --trainee x --db " + db);
  EXPECT_EQ(replay.exitCode, 2);
  EXPECT_NE(replay.output.find("99"), std::string::npos) << replay.output;
  // A replay builds inline on its recorded ticks: at live pacing that would be the servo thread.
  const Result live = run("score --replay 1 --realtime --trainee x --db " + db);
  EXPECT_NE(live.exitCode, 0);
  EXPECT_NE(live.output.find("excludes"), std::string::npos) << live.output;
  EXPECT_EQ(run("score --scenario sphere_retract --db " + db).exitCode, 2);  // no trainee
  const Result script = run("score --scenario sphere_retract --trainee x --script " +
                            path("none.json") + " --db " + db);
  EXPECT_EQ(script.exitCode, 2);
  EXPECT_NE(script.output.find("none.json"), std::string::npos) << script.output;
}

}  // namespace
}  // namespace palpa::test
