#include "palpa/haptics/keyframe_script.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "palpa/core/load_error.h"

namespace palpa::haptics {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;

class Builder {
 public:
  Builder(std::string name, std::string hand) : m_name(std::move(name)), m_hand(std::move(hand)) {}

  [[noreturn]] void fail(const std::string& problem) const {
    throw LoadError(m_name, 0,
                    (m_hand.empty() ? "" : m_hand + ": ") +
                        (m_step >= 0 ? "step " + std::to_string(m_step + 1) + ": " : "") + problem);
  }
  void setStep(int step) { m_step = step; }

  Eigen::Vector3d vector(const json& doc, const char* key) const {
    const json& v = doc.at(key);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() ||
        !v[2].is_number()) {
      fail(std::string("'") + key + "' must be three numbers");
    }
    const Eigen::Vector3d out(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    if (!out.allFinite()) fail(std::string("'") + key + "' is not finite");
    return out;
  }
  double number(const json& doc, const char* key, bool positive) const {
    if (!doc.contains(key) || !doc.at(key).is_number()) {
      fail(std::string("'") + key + "' must be a number");
    }
    const double value = doc.at(key).get<double>();
    if (!std::isfinite(value) || (positive && !(value > 0.0))) {
      fail(std::string("'") + key + "' must be a positive number");
    }
    return value;
  }

  // A keyframe at the current time.
  void keep() { m_rows.push_back(m_now); }
  void advance(double seconds) { m_now.t += seconds; }
  TrajectorySample& now() { return m_now; }
  std::vector<TrajectorySample>& rows() { return m_rows; }

 private:
  std::string m_name;
  std::string m_hand;
  int m_step = -1;
  TrajectorySample m_now;
  std::vector<TrajectorySample> m_rows;
};

// Minimum-jerk timing s(u) = 10 u^3 - 15 u^4 + 6 u^5 (Flash & Hogan 1985): a hand's point-to-
// point reach, at rest at both ends. An eased move is laid as this many keyframes on it.
constexpr int kEaseKeys = 50;
double minimumJerk(double u) {
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

bool eased(Builder& b, const json& step) {
  if (!step.contains("ease")) return false;
  if (!step["ease"].is_boolean()) b.fail("'ease' must be true or false");
  return step["ease"].get<bool>();
}

// A step's kind; grip_N alone is a step of its own (it may also ride on any other).
const char* stepKind(const json& step) {
  for (const char* kind : {"grasp_at_mm", "move_mm", "twist_deg", "hold_s", "release", "grip_N"}) {
    if (step.contains(kind)) return kind;
  }
  return nullptr;
}

// The jaws' pinch force [N] a step asks for: a number, 0 or more.
double gripOf(const Builder& b, const json& step) {
  const json& v = step.at("grip_N");
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0) {
    b.fail("'grip_N' must be a number of newtons, 0 or more");
  }
  return v.get<double>();
}

json parseJson(const std::string& text, const std::string& name) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    const size_t end = std::min<size_t>(e.byte, text.size());
    const int line =
        1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(end), '\n'));
    throw LoadError(name, line, "not valid JSON");
  } catch (const json::out_of_range&) {
    throw LoadError(name, 0, "a number out of range (beyond a double)");
  }
}

std::string readScript(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LoadError(path, 0, "cannot open the keyframe script");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// One hand's keyframes; `hand` prefixes its errors ("right: step 2: ...") in a two-handed one.
Trajectory parseHand(const json& doc, const std::string& name, const std::string& hand);

}  // namespace

Trajectory parseKeyframeScript(const std::string& text, const std::string& name) {
  return parseHand(parseJson(text, name), name, "");
}

HandScripts parseHandScripts(const std::string& text, const std::string& name) {
  const json doc = parseJson(text, name);
  if (!doc.is_object() || (!doc.contains("left") && !doc.contains("right"))) {
    return HandScripts{parseHand(doc, name, ""), std::nullopt};
  }
  for (const auto& [key, value] : doc.items()) {
    if (key != "left" && key != "right") {
      throw LoadError(name, 0, "'" + key + "': a two-handed script has only 'left' and 'right'");
    }
  }
  for (const char* hand : {"left", "right"}) {
    if (!doc.contains(hand)) {
      throw LoadError(name, 0,
                      std::string("a two-handed script needs both 'left' and 'right': '") + hand +
                          "' is missing");
    }
  }
  HandScripts out;
  out.left = parseHand(doc["left"], name, "left");
  out.right = parseHand(doc["right"], name, "right");
  return out;
}

HandScripts loadHandScripts(const std::string& path) {
  return parseHandScripts(readScript(path), path);
}

namespace {

Trajectory parseHand(const json& doc, const std::string& name, const std::string& hand) {
  Builder b(name, hand);
  if (!doc.is_object() || !doc.contains("steps") || !doc["steps"].is_array() ||
      doc["steps"].empty()) {
    b.fail("a keyframe script is an object with a non-empty 'steps' array");
  }
  if (doc.contains("start")) {
    const json& start = doc["start"];
    if (!start.is_object()) b.fail("'start' must be an object");
    if (start.contains("position_mm")) b.now().pose.position = b.vector(start, "position_mm");
    if (start.contains("orientation_wxyz")) {
      const json& q = start["orientation_wxyz"];
      if (!q.is_array() || q.size() != 4) b.fail("'orientation_wxyz' must be four numbers");
      const Eigen::Quaterniond r(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                 q[3].get<double>());
      if (!(std::abs(r.norm() - 1.0) < 1e-6)) b.fail("'orientation_wxyz' is not a unit quaternion");
      b.now().pose.orientation = r.normalized();
    }
  }
  b.keep();
  const json& steps = doc["steps"];
  for (int s = 0; s < static_cast<int>(steps.size()); ++s) {
    b.setStep(s);
    const json& step = steps[s];
    const char* kind = step.is_object() ? stepKind(step) : nullptr;
    if (kind == nullptr) {
      b.fail("expected one of grasp_at_mm, move_mm, twist_deg, hold_s, release, grip_N");
    }
    const std::string k = kind;
    if (k == "grip_N") {
      // Alone: the grip from now on, or with over_s a linear ramp to it, a key per ms so
      // that a 1 kHz device meets every value.
      const double to = gripOf(b, step);
      if (!step.contains("over_s")) {
        b.rows().back().grip_N = to;
        b.now().grip_N = to;
        continue;
      }
      const double over = b.number(step, "over_s", true);
      const double from = b.now().grip_N;
      if (!std::isfinite(from))
        b.fail("a grip ramp ('over_s') needs an earlier grip_N to start from");
      const int keys = std::max(1, static_cast<int>(std::lround(over / 1e-3)));
      for (int key = 1; key <= keys; ++key) {
        const double u = static_cast<double>(key) / keys;
        b.advance(over / keys);
        b.now().grip_N = from + u * (to - from);
        b.keep();
      }
      continue;
    }
    if (step.contains("grip_N")) {
      // On another step: the grip from the step's start.
      const double grip = gripOf(b, step);
      b.rows().back().grip_N = grip;
      b.now().grip_N = grip;
    }
    if (k == "grasp_at_mm") {
      const Eigen::Vector3d target = b.vector(step, "grasp_at_mm");
      const double approach =
          step.contains("approach_s") ? b.number(step, "approach_s", true) : 0.1;
      if (b.now().button) b.fail("grasp while already grasping: release first");
      b.advance(approach);
      b.now().pose.position = target;
      b.keep();
      // The grasp closes 1 ms after arriving, so that the arrival row still has it open.
      b.advance(1e-3);
      b.now().button = true;
      b.keep();
    } else if (k == "move_mm") {
      const Eigen::Vector3d by = b.vector(step, "move_mm");
      const double over = b.number(step, "over_s", true);
      const int keys = eased(b, step) ? kEaseKeys : 1;
      const Eigen::Vector3d from = b.now().pose.position;
      for (int key = 1; key <= keys; ++key) {
        const double u = static_cast<double>(key) / keys;
        b.advance(over / keys);
        b.now().pose.position = from + (keys == 1 ? u : minimumJerk(u)) * by;
        b.keep();
      }
    } else if (k == "twist_deg") {
      const double angle = b.number(step, "twist_deg", false) * kPi / 180.0;
      const Eigen::Vector3d axis =
          step.contains("axis") ? b.vector(step, "axis") : Eigen::Vector3d::UnitZ();
      if (!(axis.norm() > 0.0)) b.fail("'axis' must not be zero");
      const double over = b.number(step, "over_s", true);
      // Keyframes a quarter turn apart at most, so that interpolating between two of them
      // takes the turn's way round.
      const int turns = std::max(1, static_cast<int>(std::ceil(std::abs(angle) / (0.5 * kPi))));
      const int keys = eased(b, step) ? std::max(kEaseKeys, turns) : turns;
      const Eigen::Quaterniond from = b.now().pose.orientation;
      for (int key = 1; key <= keys; ++key) {
        const double u = static_cast<double>(key) / keys;
        b.advance(over / keys);
        const double share = keys == turns ? u : minimumJerk(u);
        b.now().pose.orientation =
            (Eigen::Quaterniond(Eigen::AngleAxisd(share * angle, axis.normalized())) * from)
                .normalized();
        b.keep();
      }
    } else if (k == "hold_s") {
      b.advance(b.number(step, "hold_s", true));
      b.keep();
    } else {
      if (!step["release"].is_boolean() || !step["release"].get<bool>()) {
        b.fail("'release' must be true");
      }
      if (!b.now().button) b.fail("release without a grasp");
      b.advance(1e-3);
      b.now().button = false;
      b.keep();
    }
  }
  return Trajectory::fromRows(std::move(b.rows()), name);
}

}  // namespace

Trajectory loadKeyframeScript(const std::string& path) {
  return parseKeyframeScript(readScript(path), path);
}

}  // namespace palpa::haptics
