#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "commands.h"
#include "json_file.h"
#include "palpa/core/load_error.h"
#include "palpa/data/metrics.h"
#include "palpa/data/sample_fields.h"
#include "palpa/data/session_store.h"
#include "source_options.h"

namespace palpa::app {
namespace {

using nlohmann::json;

struct ListOptions {
  SourceOptions source;
  std::string trainee;
  std::string jsonPath;
  std::string csvPath;
  std::string session;  // samples: whose, by id or uuid
  bool cohort = false;  // report: every trainee's
};

std::string scoreText(const data::SessionInfo& s) {
  if (!s.score) return "-";
  char text[16];
  std::snprintf(text, sizeof text, "%.1f", *s.score);
  return text;
}

json sessionJson(const data::SessionInfo& s) {
  return {{"id", s.id},
          {"uuid", s.uuid},
          {"station", s.station},
          {"trainee", s.trainee},
          {"scenario", s.scenario},
          {"organ", s.organ},
          {"device", s.device},
          {"status", s.status},
          {"started", s.started},
          {"ended", s.ended},
          {"samples", s.samples},
          {"score", s.score ? json(*s.score) : json(nullptr)}};
}

int runSessions(const ListOptions& o) {
  const std::unique_ptr<data::SessionSource> store = openSource(o.source);
  const std::vector<data::SessionInfo> sessions = store->sessions(o.trainee);
  if (!o.jsonPath.empty()) {
    json all = json::array();
    for (const data::SessionInfo& s : sessions) all.push_back(sessionJson(s));
    writeJsonFile(o.jsonPath, all);
  }
  std::printf("%5s  %-16s %-16s %-11s %-11s %-20s %8s %6s\n", "id", "trainee", "scenario", "organ",
              "status", "started (UTC)", "samples", "score");
  for (const data::SessionInfo& s : sessions) {
    std::printf("%5lld  %-16s %-16s %-11s %-11s %-20s %8lld %6s\n", static_cast<long long>(s.id),
                s.trainee.c_str(), s.scenario.c_str(), s.organ.c_str(), s.status.c_str(),
                s.started.c_str(), static_cast<long long>(s.samples), scoreText(s).c_str());
  }
  if (sessions.empty()) std::printf("no sessions in %s\n", store->where().c_str());
  return 0;
}

int runTrainees(const ListOptions& o) {
  const std::unique_ptr<data::SessionSource> store = openSource(o.source);
  const std::vector<data::TraineeInfo> trainees = store->trainees();
  if (!o.jsonPath.empty()) {
    json all = json::array();
    for (const data::TraineeInfo& t : trainees) {
      all.push_back({{"name", t.name}, {"sessions", t.sessions}, {"created", t.created}});
    }
    writeJsonFile(o.jsonPath, all);
  }
  std::printf("%-24s %8s  %s\n", "trainee", "sessions", "since (UTC)");
  for (const data::TraineeInfo& t : trainees) {
    std::printf("%-24s %8d  %s\n", t.name.c_str(), t.sessions, t.created.c_str());
  }
  if (trainees.empty()) std::printf("no trainees in %s\n", store->where().c_str());
  return 0;
}

// The figures an instructor follows across sessions, in report units.
const char* const kReportMetrics[] = {"task_progress",     "completion_time_s", "peak_force_N",
                                      "time_above_safe_s", "path_length_mm",    "max_strain"};

std::string csvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

// Every trainee's first, last and best scores, and the stations they trained on.
int runCohort(const data::SessionSource& store, const ListOptions& o) {
  struct Row {
    std::string trainee;
    int sessions = 0;
    double first = 0.0, last = 0.0, best = 0.0;
    std::string firstStarted, lastStarted;
    std::set<std::string> stations;
  };
  std::map<std::string, Row> rows;
  for (const data::SessionInfo& s : store.sessions()) {  // in start order
    if (!s.score) continue;
    Row& row = rows[s.trainee];
    if (row.sessions++ == 0) {
      row.trainee = s.trainee;
      row.first = row.best = *s.score;
      row.firstStarted = s.started;
    }
    row.last = *s.score;
    row.lastStarted = s.started;
    row.best = std::max(row.best, *s.score);
    if (!s.station.empty()) row.stations.insert(s.station);
  }
  if (rows.empty()) {
    std::fprintf(stderr, "palpa report: no scored sessions in %s\n", store.where().c_str());
    return 1;
  }
  std::printf("%-24s %8s %8s %6s %6s %6s %8s  %s\n", "trainee", "sessions", "stations", "first",
              "last", "best", "change", "since (UTC)");
  json all = json::array();
  for (const auto& [name, r] : rows) {
    std::printf("%-24s %8d %8zu %6.1f %6.1f %6.1f %+8.1f  %s\n", name.c_str(), r.sessions,
                r.stations.size(), r.first, r.last, r.best, r.last - r.first,
                r.firstStarted.c_str());
    all.push_back({{"trainee", name},
                   {"sessions", r.sessions},
                   {"stations", r.stations.size()},
                   {"first_score", r.first},
                   {"last_score", r.last},
                   {"best_score", r.best},
                   {"first_started", r.firstStarted},
                   {"last_started", r.lastStarted}});
  }
  if (!o.jsonPath.empty()) writeJsonFile(o.jsonPath, {{"cohort", all}});
  if (!o.csvPath.empty()) {
    std::ofstream csv(o.csvPath);
    if (!csv) throw LoadError(o.csvPath, 0, "cannot open for writing");
    csv << "trainee,sessions,stations,first_score,last_score,best_score,first_started,"
           "last_started\n";
    for (const json& r : all) {
      csv << csvField(r["trainee"]) << ',' << r["sessions"].get<int>() << ','
          << r["stations"].get<std::size_t>() << ',' << r["first_score"].get<double>() << ','
          << r["last_score"].get<double>() << ',' << r["best_score"].get<double>() << ','
          << csvField(r["first_started"]) << ',' << csvField(r["last_started"]) << '\n';
    }
    csv.close();
    if (!csv) throw LoadError(o.csvPath, 0, "write failed (disk full?)");
  }
  return 0;
}

int runReport(const ListOptions& o) {
  const std::unique_ptr<data::SessionSource> store = openSource(o.source);
  if (o.cohort) return runCohort(*store, o);
  if (o.trainee.empty()) throw std::invalid_argument("report: give --trainee NAME, or --cohort");
  std::vector<data::SessionInfo> scored;
  for (const data::SessionInfo& s : store->sessions(o.trainee)) {
    if (s.score) scored.push_back(s);
  }
  if (scored.empty()) {
    std::fprintf(stderr, "palpa report: no scored sessions for trainee '%s' in %s\n",
                 o.trainee.c_str(), store->where().c_str());
    return 1;
  }
  json rows = json::array();
  for (const data::SessionInfo& s : scored) {
    json row = sessionJson(s);
    const std::vector<data::Metric> metrics = store->metrics(s.id);
    for (const char* name : kReportMetrics) {
      const double v = data::metricValue(metrics, name);
      row["metrics"][name] = std::isnan(v) ? json(nullptr) : json(v);
    }
    rows.push_back(row);
  }
  double best = 0.0;
  for (const data::SessionInfo& s : scored) best = std::max(best, *s.score);
  const double first = *scored.front().score, last = *scored.back().score;
  std::printf("trainee %s: %zu scored session(s); first %.1f, last %.1f (%+.1f), best %.1f\n",
              o.trainee.c_str(), scored.size(), first, last, last - first, best);
  std::printf("%5s  %-20s %-16s %6s %8s %9s %8s %9s %9s\n", "id", "started (UTC)", "scenario",
              "score", "progress", "time [s]", "peak [N]", ">safe [s]", "path [mm]");
  for (const json& r : rows) {
    const json& m = r["metrics"];
    auto num = [&](const char* k) { return m[k].is_null() ? NAN : m[k].get<double>(); };
    std::printf("%5lld  %-20s %-16s %6.1f %8.2f %9.2f %8.2f %9.3f %9.1f\n",
                r["id"].get<long long>(), r["started"].get<std::string>().c_str(),
                r["scenario"].get<std::string>().c_str(), r["score"].get<double>(),
                num("task_progress"), num("completion_time_s"), num("peak_force_N"),
                num("time_above_safe_s"), num("path_length_mm"));
  }
  if (!o.jsonPath.empty()) {
    writeJsonFile(o.jsonPath, {{"trainee", o.trainee},
                               {"sessions", rows},
                               {"first_score", first},
                               {"last_score", last},
                               {"best_score", best}});
  }
  if (!o.csvPath.empty()) {
    std::ofstream csv(o.csvPath);
    if (!csv) throw LoadError(o.csvPath, 0, "cannot open for writing");
    csv << "session,started,scenario,organ,status,score";
    for (const char* name : kReportMetrics) csv << ',' << name;
    csv << '\n';
    for (const json& r : rows) {
      csv << r["id"].get<long long>() << ',' << csvField(r["started"]) << ','
          << csvField(r["scenario"]) << ',' << csvField(r["organ"]) << ',' << csvField(r["status"])
          << ',' << r["score"].get<double>();
      for (const char* name : kReportMetrics) {
        csv << ',';
        if (!r["metrics"][name].is_null()) csv << r["metrics"][name].get<double>();
      }
      csv << '\n';
    }
    csv.close();
    if (!csv) throw LoadError(o.csvPath, 0, "write failed (disk full?)");
  }
  return 0;
}

// One session's samples, every column of data/sample_fields.h in its order: CSV with the
// columns as its header (a NaN, stored as NULL, is an empty field; %.17g reads back exactly),
// and JSON as {"session", "units": {column: unit}, "samples": [{column: value}]}.
void writeSamplesCsv(std::FILE* out, const std::vector<core::ServoSample>& samples) {
  for (int k = 0; k < data::kSampleFieldCount; ++k) {
    std::fprintf(out, "%s%s", k == 0 ? "" : ",", data::kSampleFields[k].column);
  }
  std::fputc('\n', out);
  for (const core::ServoSample& s : samples) {
    data::visitSample(s, [&](int k, auto value) {
      if (k > 0) std::fputc(',', out);
      if constexpr (std::is_same_v<decltype(value), double>) {
        if (!std::isnan(value)) std::fprintf(out, "%.17g", value);
      } else {
        std::fprintf(out, "%lld", static_cast<long long>(value));
      }
    });
    std::fputc('\n', out);
  }
}

// Streamed a row at a time, so that an hour's session (3.6 million ticks) is never one tree.
void writeSamplesJson(const std::string& path, std::int64_t session,
                      const std::vector<core::ServoSample>& samples) {
  std::ofstream out(path);
  if (!out) throw LoadError(path, 0, "cannot open for writing");
  json units = json::object();
  for (const data::SampleField& field : data::kSampleFields) units[field.column] = field.unit;
  out << "{\"session\":" << session << ",\"units\":" << units.dump() << ",\"samples\":[";
  json row = json::object();
  for (std::size_t n = 0; n < samples.size(); ++n) {
    data::visitSample(samples[n],
                      [&](int k, auto value) { row[data::kSampleFields[k].column] = value; });
    out << (n == 0 ? "" : ",") << row.dump();
  }
  out << "]}\n";
  out.close();
  if (!out) throw LoadError(path, 0, "write failed (disk full?)");
}

int runSamples(const ListOptions& o) {
  const std::unique_ptr<data::SessionSource> store = openSource(o.source);
  const std::int64_t session = store->findSession(o.session);  // a missing one names the file
  const std::vector<core::ServoSample> samples = store->samples(session);
  if (!o.jsonPath.empty()) writeSamplesJson(o.jsonPath, session, samples);
  if (!o.csvPath.empty() || o.jsonPath.empty()) {
    std::FILE* out = o.csvPath.empty() ? stdout : std::fopen(o.csvPath.c_str(), "w");
    if (out == nullptr) throw LoadError(o.csvPath, 0, "cannot open for writing");
    writeSamplesCsv(out, samples);
    if (out != stdout && std::fclose(out) != 0) {
      throw LoadError(o.csvPath, 0, "write failed (disk full?)");
    }
  }
  return 0;
}

}  // namespace

Action addSessionsCommands(CLI::App& app) {
  auto sessions = std::make_shared<ListOptions>();
  CLI::App* s = app.add_subcommand("sessions", "List the recorded sessions");
  s->add_option("--trainee", sessions->trainee, "only this trainee's");
  addSourceOptions(s, sessions->source);
  s->add_option("--json", sessions->jsonPath, "also write them as JSON");

  auto trainees = std::make_shared<ListOptions>();
  CLI::App* t = app.add_subcommand("trainees", "List the trainees and their session counts");
  addSourceOptions(t, trainees->source);
  t->add_option("--json", trainees->jsonPath, "also write them as JSON");

  auto report = std::make_shared<ListOptions>();
  CLI::App* r = app.add_subcommand("report", "A trainee's progress across scored sessions");
  CLI::Option* cohort = r->add_flag(
      "--cohort", report->cohort,
      "every trainee's first, last and best scores, across the stations (one per line)");
  r->add_option("--trainee", report->trainee, "whose")->excludes(cohort);
  addSourceOptions(r, report->source);
  r->add_option("--json", report->jsonPath, "export as JSON");
  r->add_option("--csv", report->csvPath, "export as CSV");

  auto samples = std::make_shared<ListOptions>();
  CLI::App* d = app.add_subcommand("samples", "Dump a session's recorded ticks as CSV or JSON");
  d->add_option("session", samples->session, "the session's id or uuid")->required();
  addSourceOptions(d, samples->source);
  d->add_option("--csv", samples->csvPath, "write them as CSV (default: CSV on stdout)");
  d->add_option("--json", samples->jsonPath, "write them as JSON");

  return [=, &app] {
    if (app.got_subcommand(s)) return runSessions(*sessions);
    if (app.got_subcommand(d)) return runSamples(*samples);
    if (app.got_subcommand(t)) return runTrainees(*trainees);
    return runReport(*report);
  };
}

}  // namespace palpa::app
