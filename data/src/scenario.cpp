#include "palpa/data/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "palpa/core/load_error.h"

namespace palpa::data {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// The rubric's items, in the order the score lists them.
const std::set<std::string> kWeightNames = {"completion", "force",  "time",  "economy",
                                            "smoothness", "tissue", "damage"};
const std::set<std::string> kTopFields = {"name",   "description",  "organ",   "task", "limits",
                                          "script", "rough_script", "weights", "model"};
const std::set<std::string> kTaskFields = {"kind",        "target_mm", "direction",
                                           "distance_mm", "angle_deg", "tolerance_mm"};
const std::set<std::string> kLimitFields = {"safe_force_N", "time_s"};

// Plausible bounds, to catch unit slips (metres for mm, mN for N) rather than to judge the
// task: the largest built-in organ is ~250 mm, a PHANToM Premium 3.0 peaks at 22 N.
constexpr double kMaxDistance_mm = 250.0;
constexpr double kMaxTolerance_mm = 100.0;
constexpr double kMaxAngle_deg = 180.0;
constexpr double kMaxSafeForce_N = 50.0;
constexpr double kMaxTime_s = 3600.0;

// The 1-based line of nlohmann's 1-based byte position `byte` (the character it stopped at).
int lineOf(const std::string& text, std::size_t byte) {
  const std::size_t end = std::min(byte > 0 ? byte - 1 : 0, text.size());
  return 1 +
         static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(end), '\n'));
}

const char* kindName(TaskKind kind) {
  switch (kind) {
    case TaskKind::Retract:
      return "retract";
    case TaskKind::Twist:
      return "twist";
    case TaskKind::Probe:
      return "probe";
  }
  return "retract";
}

// Reads one object's fields, each named by its dotted path in errors.
class Reader {
 public:
  explicit Reader(std::string file) : m_file(std::move(file)) {}

  [[noreturn]] void fail(const std::string& problem) const { throw LoadError(m_file, 0, problem); }

  void checkFields(const json& doc, const std::string& prefix,
                   const std::set<std::string>& known) const {
    if (!doc.is_object()) fail("'" + trimmed(prefix) + "' must be an object");
    for (const auto& item : doc.items()) {
      if (known.count(item.key()) == 0) fail("unknown field '" + prefix + item.key() + "'");
    }
  }

  const json& require(const json& doc, const std::string& prefix, const char* key) const {
    if (!doc.contains(key)) fail("missing field '" + prefix + key + "'");
    return doc.at(key);
  }

  std::string string(const json& doc, const std::string& prefix, const char* key) const {
    const json& v = require(doc, prefix, key);
    if (!v.is_string()) fail("'" + prefix + key + "' must be a string");
    return v.get<std::string>();
  }

  // A number in (0, max].
  double positive(const json& doc, const std::string& prefix, const char* key, double max,
                  const char* unit) const {
    const json& v = require(doc, prefix, key);
    if (!v.is_number()) fail("'" + prefix + key + "' must be a number");
    const double value = v.get<double>();
    if (!std::isfinite(value) || !(value > 0.0) || value > max) {
      std::ostringstream out;
      out << "'" << prefix << key << "' is out of range: " << value
          << " (expected more than 0, at most " << max << " " << unit << ")";
      fail(out.str());
    }
    return value;
  }

  Eigen::Vector3d vector(const json& doc, const std::string& prefix, const char* key) const {
    const json& v = require(doc, prefix, key);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number()) {
      fail("'" + prefix + key + "' must be three numbers");
    }
    const Eigen::Vector3d out(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    if (!out.allFinite()) fail("'" + prefix + key + "' is not finite");
    return out;
  }

 private:
  static std::string trimmed(const std::string& prefix) {
    return prefix.empty() ? std::string("scenario") : prefix.substr(0, prefix.size() - 1);
  }

  std::string m_file;
};

ScenarioTask parseTask(const json& doc, const Reader& r) {
  const std::string p = "task.";
  r.checkFields(doc, p, kTaskFields);
  ScenarioTask task;
  const std::string kind = r.string(doc, p, "kind");
  if (kind == "retract") {
    task.kind = TaskKind::Retract;
  } else if (kind == "twist") {
    task.kind = TaskKind::Twist;
  } else if (kind == "probe") {
    task.kind = TaskKind::Probe;
  } else {
    r.fail("'task.kind' must be retract, twist or probe, not '" + kind + "'");
  }
  task.target_mm = r.vector(doc, p, "target_mm");
  if (doc.contains("direction")) {
    const Eigen::Vector3d d = r.vector(doc, p, "direction");
    if (!(d.norm() > 1e-9)) r.fail("'task.direction' must not be zero");
    task.direction = d.normalized();
  }
  // Each kind takes its own size and refuses the other's, which would be silently ignored.
  if (task.kind == TaskKind::Twist) {
    if (doc.contains("distance_mm")) r.fail("'task.distance_mm' is not used by a twist");
    task.angle_deg = r.positive(doc, p, "angle_deg", kMaxAngle_deg, "deg");
  } else {
    if (doc.contains("angle_deg")) {
      r.fail(std::string("'task.angle_deg' is not used by a ") + kindName(task.kind));
    }
    task.distance_mm = r.positive(doc, p, "distance_mm", kMaxDistance_mm, "mm");
  }
  if (doc.contains("tolerance_mm")) {
    task.tolerance_mm = r.positive(doc, p, "tolerance_mm", kMaxTolerance_mm, "mm");
  }
  return task;
}

std::map<std::string, double> parseWeights(const json& doc, const Reader& r) {
  r.checkFields(doc, "weights.", kWeightNames);
  std::map<std::string, double> weights;
  double sum = 0.0;
  for (const auto& item : doc.items()) {
    const std::string name = "weights." + item.key();
    if (!item.value().is_number()) r.fail("'" + name + "' must be a number");
    const double w = item.value().get<double>();
    if (!std::isfinite(w) || w < 0.0) r.fail("'" + name + "' must not be negative");
    weights[item.key()] = w;
    sum += w;
  }
  if (!(sum > 0.0)) r.fail("'weights' must not all be zero");
  // Damage is an item of every rubric: weights written before it (a scenario file or a
  // session's snapshot) give it a tenth of the total, the others keeping their proportions.
  if (weights.count("damage") == 0) weights["damage"] = sum / 9.0;
  return weights;
}

std::string builtInScenarioDirectory() {
  if (const char* dir = std::getenv("PALPA_DATA_DIR"); dir != nullptr && *dir != '\0') {
    return (fs::path(dir) / "scenarios").string();
  }
  return (fs::path(PALPA_DATA_DIR) / "scenarios").string();
}

}  // namespace

Scenario parseScenario(const std::string& text, const std::string& path) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw LoadError(path, lineOf(text, e.byte), "not valid JSON");
  }
  const Reader r(path);
  r.checkFields(doc, "", kTopFields);
  Scenario s;
  s.sourcePath = path;
  s.name = r.string(doc, "", "name");
  if (s.name.empty()) r.fail("'name' must not be empty");
  if (doc.contains("description")) s.description = r.string(doc, "", "description");
  s.organ = r.string(doc, "", "organ");
  if (s.organ.empty()) r.fail("'organ' must not be empty");
  s.task = parseTask(r.require(doc, "", "task"), r);

  const json& limits = r.require(doc, "", "limits");
  r.checkFields(limits, "limits.", kLimitFields);
  // The file says N, the simulation works in mN.
  s.safeForce_mN = 1000.0 * r.positive(limits, "limits.", "safe_force_N", kMaxSafeForce_N, "N");
  s.timeLimit_s = r.positive(limits, "limits.", "time_s", kMaxTime_s, "s");

  // Scripts are relative to the scenario's own folder, so that the data folder can move as a
  // whole.
  auto scriptField = [&](const char* field) {
    const std::string script = r.string(doc, "", field);
    if (script.empty()) r.fail(std::string("'") + field + "' must not be empty");
    fs::path p(script);
    if (p.is_relative()) p = fs::path(path).parent_path() / p;
    return fs::absolute(p).lexically_normal().string();
  };
  if (doc.contains("script")) s.scriptPath = scriptField("script");
  if (doc.contains("rough_script")) s.roughScriptPath = scriptField("rough_script");
  if (doc.contains("weights")) s.weights = parseWeights(doc.at("weights"), r);
  if (doc.contains("model")) {
    const std::string model = r.string(doc, "", "model");
    if (model != "tissue" && model != "paper") r.fail("'model' must be \"tissue\" or \"paper\"");
    s.model = model == "paper" ? core::GraspModel::Paper : core::GraspModel::Tissue;
  }
  return s;
}

Scenario loadScenario(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LoadError(path, 0, "cannot open the scenario");
  std::stringstream text;
  text << in.rdbuf();
  return parseScenario(text.str(), path);
}

std::string scenarioJson(const Scenario& scenario) {
  const ScenarioTask& t = scenario.task;
  json task = {{"kind", kindName(t.kind)},
               {"target_mm", {t.target_mm.x(), t.target_mm.y(), t.target_mm.z()}},
               {"direction", {t.direction.x(), t.direction.y(), t.direction.z()}},
               {"tolerance_mm", t.tolerance_mm}};
  if (t.kind == TaskKind::Twist) {
    task["angle_deg"] = t.angle_deg;
  } else {
    task["distance_mm"] = t.distance_mm;
  }
  json doc = {
      {"name", scenario.name},
      {"description", scenario.description},
      {"organ", scenario.organ},
      {"task", task},
      {"limits",
       {{"safe_force_N", scenario.safeForce_mN / 1000.0}, {"time_s", scenario.timeLimit_s}}}};
  if (!scenario.scriptPath.empty()) doc["script"] = scenario.scriptPath;
  if (!scenario.roughScriptPath.empty()) doc["rough_script"] = scenario.roughScriptPath;
  if (!scenario.weights.empty()) doc["weights"] = scenario.weights;
  doc["model"] = scenario.model == core::GraspModel::Paper ? "paper" : "tissue";
  return doc.dump();
}

std::vector<std::string> builtInScenarioNames() {
  std::vector<std::string> names;
  std::error_code ec;
  const fs::path dir = builtInScenarioDirectory();
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) && e.path().extension() == ".json") {
      names.push_back(e.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

Scenario resolveScenario(const std::string& nameOrFile) {
  std::error_code ec;
  const std::vector<std::string> names = builtInScenarioNames();
  if (std::find(names.begin(), names.end(), nameOrFile) != names.end()) {
    return loadScenario((fs::path(builtInScenarioDirectory()) / (nameOrFile + ".json")).string());
  }
  // Anything that looks like a path is read as one, so that its own error names the file.
  if (fs::exists(nameOrFile, ec) || nameOrFile.find('/') != std::string::npos ||
      fs::path(nameOrFile).extension() == ".json") {
    return loadScenario(nameOrFile);
  }
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  throw LoadError(nameOrFile, 0,
                  "no such scenario or file (built in: " + (known.empty() ? "none" : known) + ")");
}

}  // namespace palpa::data
