#include "palpa/haptics/trajectory.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "palpa/core/load_error.h"

namespace palpa::haptics {
namespace {

constexpr const char* kHeader = "t,x,y,z,qw,qx,qy,qz,button";
// A quaternion whose norm is off by more than this is a mistake, not rounding.
constexpr double kUnitTolerance = 1e-3;

std::string trim(const std::string& s) {
  const size_t first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  const size_t last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

}  // namespace

Trajectory Trajectory::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LoadError(path, 0, "cannot open the trajectory file");
  return parse(in, path);
}

Trajectory Trajectory::parse(std::istream& in, const std::string& name) {
  Trajectory trajectory;
  std::string line;
  int lineNumber = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineNumber;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      std::string compact;
      std::remove_copy(line.begin(), line.end(), std::back_inserter(compact), ' ');
      if (compact != kHeader) {
        throw LoadError(name, lineNumber,
                        "expected the header '" + std::string(kHeader) + "', found '" + line + "'");
      }
      header = true;
      continue;
    }
    double v[9];
    std::stringstream fields(line);
    std::string field;
    int count = 0;
    while (std::getline(fields, field, ',')) {
      if (count == 9) throw LoadError(name, lineNumber, "more than 9 fields");
      field = trim(field);
      const char* end = field.data() + field.size();
      const auto [ptr, ec] = std::from_chars(field.data(), end, v[count]);
      if (ec != std::errc() || ptr != end || field.empty()) {
        throw LoadError(
            name, lineNumber,
            "field " + std::to_string(count + 1) + " ('" + field + "') is not a number");
      }
      if (!std::isfinite(v[count])) {
        throw LoadError(name, lineNumber, "field " + std::to_string(count + 1) + " is not finite");
      }
      ++count;
    }
    if (count != 9) {
      throw LoadError(
          name, lineNumber,
          "expected 9 fields (" + std::string(kHeader) + "), found " + std::to_string(count));
    }
    TrajectorySample row;
    row.t = v[0];
    row.pose.position = Eigen::Vector3d(v[1], v[2], v[3]);
    const Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (std::abs(q.norm() - 1.0) > kUnitTolerance) {
      throw LoadError(
          name, lineNumber,
          "the quaternion is not a unit quaternion (norm " + std::to_string(q.norm()) + ")");
    }
    row.pose.orientation = q.normalized();
    if (v[8] != 0.0 && v[8] != 1.0) throw LoadError(name, lineNumber, "button must be 0 or 1");
    row.button = v[8] == 1.0;
    if (!trajectory.m_rows.empty() && !(row.t > trajectory.m_rows.back().t)) {
      throw LoadError(name, lineNumber, "time does not increase");
    }
    trajectory.m_rows.push_back(row);
  }
  if (!header) throw LoadError(name, 0, "empty trajectory: no header");
  if (trajectory.m_rows.empty()) throw LoadError(name, 0, "the trajectory has no rows");
  return trajectory;
}

Trajectory Trajectory::fromRows(std::vector<TrajectorySample> rows, const std::string& name) {
  if (rows.empty()) throw LoadError(name, 0, "the trajectory has no rows");
  for (size_t k = 1; k < rows.size(); ++k) {
    if (!(rows[k].t > rows[k - 1].t)) throw LoadError(name, 0, "time does not increase");
  }
  Trajectory trajectory;
  trajectory.m_rows = std::move(rows);
  return trajectory;
}

TrajectorySample Trajectory::sample(double t) const noexcept {
  if (t <= m_rows.front().t) return m_rows.front();
  if (t >= m_rows.back().t) return m_rows.back();
  const auto next =
      std::upper_bound(m_rows.begin(), m_rows.end(), t,
                       [](double value, const TrajectorySample& row) { return value < row.t; });
  const TrajectorySample& b = *next;
  const TrajectorySample& a = *(next - 1);
  const double u = (t - a.t) / (b.t - a.t);
  TrajectorySample out;
  out.t = t;
  out.pose.position = (1.0 - u) * a.pose.position + u * b.pose.position;
  out.pose.orientation = a.pose.orientation.slerp(u, b.pose.orientation);
  out.button = a.button;
  out.grip_N = a.grip_N;
  return out;
}

}  // namespace palpa::haptics
