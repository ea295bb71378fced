#include "palpa/haptics/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "palpa/core/load_error.h"

namespace palpa::haptics {
namespace {

using Eigen::Vector3d;

constexpr const char* kHeader = "t,x,y,z,qw,qx,qy,qz,button\n";

Trajectory parseText(const std::string& text, const std::string& name = "test.csv") {
  std::istringstream in(text);
  return Trajectory::parse(in, name);
}

// Parses `text`, expects a LoadError, and checks that it names `name` and `line`.
void expectLoadError(const std::string& text, int line, const std::string& mentions = "") {
  try {
    parseText(text, "traj.csv");
    FAIL() << "no error for:\n" << text;
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), "traj.csv");
    EXPECT_EQ(e.line(), line) << e.what();
    const std::string what = e.what();
    const std::string prefix = line > 0 ? "traj.csv:" + std::to_string(line) + ":" : "traj.csv:";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
    if (!mentions.empty()) {
      EXPECT_NE(what.find(mentions), std::string::npos) << what;
    }
  }
}

// The rotation angle between two orientations [rad].
double angleBetween(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

TEST(Trajectory, ParsesRowsSkippingCommentsAndBlankLines) {
  const Trajectory tr = parseText(
      "# a scripted grasp\n"
      "\n" +
      std::string(kHeader) +
      "# approach\n"
      "0,1,2,3,1,0,0,0,0\n"
      "\n"
      "   \n"
      "0.5, 10.5, -2, 3.25, 0.7071067811865476, 0, 0, 0.7071067811865476, 1\n"
      "# hold\n"
      "2,0,0,-40,1,0,0,0,1\n");
  ASSERT_EQ(tr.rows().size(), 3u);
  EXPECT_EQ(tr.startTime(), 0.0);
  EXPECT_EQ(tr.endTime(), 2.0);
  const TrajectorySample& second = tr.rows()[1];
  EXPECT_EQ(second.t, 0.5);
  EXPECT_EQ(second.pose.position, Vector3d(10.5, -2, 3.25));
  EXPECT_NEAR(angleBetween(second.pose.orientation,
                           Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()))),
              0.0, 1e-12);
  EXPECT_TRUE(second.button);
  EXPECT_FALSE(tr.rows()[0].button);
  EXPECT_EQ(tr.rows()[2].pose.position, Vector3d(0, 0, -40));
}

TEST(Trajectory, AcceptsWindowsLineEndings) {
  const Trajectory tr = parseText(
      "t,x,y,z,qw,qx,qy,qz,button\r\n"
      "0,1,2,3,1,0,0,0,0\r\n"
      "1,4,5,6,1,0,0,0,1\r\n");
  ASSERT_EQ(tr.rows().size(), 2u);
  EXPECT_EQ(tr.rows()[1].pose.position, Vector3d(4, 5, 6));
  EXPECT_TRUE(tr.rows()[1].button);
}

TEST(Trajectory, NearlyUnitQuaternionIsNormalised) {
  // Rounding in a hand-written file (norm 1.0004) is accepted and fixed.
  const Trajectory tr = parseText(std::string(kHeader) + "0,0,0,0,1.0004,0,0,0,0\n");
  EXPECT_NEAR(tr.rows()[0].pose.orientation.norm(), 1.0, 1e-15);
}

TEST(Trajectory, PositionIsInterpolatedLinearly) {
  const Trajectory tr = parseText(std::string(kHeader) +
                                  "0,0,0,0,1,0,0,0,0\n"
                                  "2,10,20,-30,1,0,0,0,0\n"
                                  "3,10,20,-40,1,0,0,0,0\n");
  EXPECT_LT((tr.sample(0.5).pose.position - Vector3d(2.5, 5, -7.5)).norm(), 1e-12);
  EXPECT_LT((tr.sample(1.0).pose.position - Vector3d(5, 10, -15)).norm(), 1e-12);
  EXPECT_LT((tr.sample(2.25).pose.position - Vector3d(10, 20, -32.5)).norm(), 1e-12);
  EXPECT_EQ(tr.sample(2.0).pose.position, Vector3d(10, 20, -30));  // exactly a row
  EXPECT_EQ(tr.sample(1.0).t, 1.0);
}

TEST(Trajectory, OrientationIsSlerped) {
  // Identity to 90 degrees about z: halfway is 45 degrees about z, a quarter 22.5.
  const Eigen::Quaterniond quarterTurn(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()));
  std::ostringstream text;
  text.precision(17);
  text << kHeader << "0,0,0,0,1,0,0,0,0\n"
       << "1,0,0,0," << quarterTurn.w() << ",0,0," << quarterTurn.z() << ",0\n";
  const Trajectory tr = parseText(text.str());
  for (const double u : {0.25, 0.5, 0.8}) {
    const Eigen::Quaterniond expected(Eigen::AngleAxisd(u * M_PI / 2, Vector3d::UnitZ()));
    EXPECT_NEAR(angleBetween(tr.sample(u).pose.orientation, expected), 0.0, 1e-12) << "u " << u;
    EXPECT_NEAR(tr.sample(u).pose.orientation.norm(), 1.0, 1e-12);
  }
  // 45 degrees about z maps x to (1,1,0)/sqrt 2.
  const Vector3d x = tr.sample(0.5).pose.orientation * Vector3d::UnitX();
  EXPECT_LT((x - Vector3d(1, 1, 0) / std::sqrt(2.0)).norm(), 1e-12);
}

TEST(Trajectory, SlerpTakesTheShortWayForANegatedQuaternion) {
  // -q is the same rotation as q: halfway from identity to -(90 deg about z) is still
  // 45 degrees about z, not the long way round.
  const double h = std::sqrt(0.5);
  std::ostringstream text;
  text.precision(17);
  text << kHeader << "0,0,0,0,1,0,0,0,0\n"
       << "1,0,0,0," << -h << ",0,0," << -h << ",0\n";
  const Trajectory tr = parseText(text.str());
  const Eigen::Quaterniond expected(Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitZ()));
  EXPECT_NEAR(angleBetween(tr.sample(0.5).pose.orientation, expected), 0.0, 1e-12);
}

TEST(Trajectory, ButtonComesFromTheRowAtOrBeforeT) {
  const Trajectory tr = parseText(std::string(kHeader) +
                                  "0,0,0,0,1,0,0,0,0\n"
                                  "1,0,0,0,1,0,0,0,1\n"
                                  "2,0,0,0,1,0,0,0,0\n"
                                  "3,0,0,0,1,0,0,0,1\n");
  EXPECT_FALSE(tr.sample(0.0).button);
  EXPECT_FALSE(tr.sample(0.999).button);
  EXPECT_TRUE(tr.sample(1.0).button);
  EXPECT_TRUE(tr.sample(1.5).button);
  EXPECT_TRUE(tr.sample(1.999).button);
  EXPECT_FALSE(tr.sample(2.0).button);
  EXPECT_FALSE(tr.sample(2.5).button);
  EXPECT_TRUE(tr.sample(3.0).button);
}

TEST(Trajectory, SampleClampsAtBothEnds) {
  const Trajectory tr = parseText(std::string(kHeader) +
                                  "1,1,2,3,1,0,0,0,1\n"
                                  "2,4,5,6,0,1,0,0,0\n");
  EXPECT_EQ(tr.sample(-10.0).pose.position, Vector3d(1, 2, 3));
  EXPECT_EQ(tr.sample(0.999).pose.position, Vector3d(1, 2, 3));
  EXPECT_TRUE(tr.sample(-10.0).button);
  EXPECT_NEAR(angleBetween(tr.sample(-1.0).pose.orientation, Eigen::Quaterniond::Identity()), 0.0,
              1e-15);
  EXPECT_EQ(tr.sample(2.0).pose.position, Vector3d(4, 5, 6));
  EXPECT_EQ(tr.sample(1e9).pose.position, Vector3d(4, 5, 6));
  EXPECT_FALSE(tr.sample(1e9).button);
  // 180 degrees about x.
  EXPECT_NEAR(angleBetween(tr.sample(50.0).pose.orientation,
                           Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Vector3d::UnitX()))),
              0.0, 1e-12);
}

TEST(Trajectory, SingleRowIsConstant) {
  const Trajectory tr = parseText(std::string(kHeader) + "0.5,7,8,9,1,0,0,0,1\n");
  EXPECT_EQ(tr.startTime(), 0.5);
  EXPECT_EQ(tr.endTime(), 0.5);
  for (const double t : {-1.0, 0.5, 3.0}) {
    EXPECT_EQ(tr.sample(t).pose.position, Vector3d(7, 8, 9));
    EXPECT_TRUE(tr.sample(t).button);
  }
}

TEST(Trajectory, WrongHeaderNamesItsLine) {
  // Line 1 is a comment, line 2 blank, line 3 the bad header.
  expectLoadError("# comment\n\nt,x,y,z,qx,qy,qz,qw,button\n0,0,0,0,1,0,0,0,0\n", 3, "header");
  expectLoadError("0,0,0,0,1,0,0,0,0\n", 1, "header");
}

TEST(Trajectory, MalformedNumberNamesItsLine) {
  const std::string rows = std::string(kHeader) + "0,0,0,0,1,0,0,0,0\n";
  expectLoadError(rows + "1,0,abc,0,1,0,0,0,0\n", 3, "field 3");
  expectLoadError(rows + "1,0,2.5x,0,1,0,0,0,0\n", 3, "field 3");
  expectLoadError(rows + "1,0,0,0,1,0,0,0,\n# trailing comment\n", 3);
  expectLoadError(rows + "1,,0,0,1,0,0,0,0\n", 3, "field 2");
}

TEST(Trajectory, WrongFieldCountNamesItsLine) {
  const std::string rows = std::string(kHeader) + "0,0,0,0,1,0,0,0,0\n";
  expectLoadError(rows + "1,0,0,0,1,0,0,0\n", 3, "found 8");
  expectLoadError(rows + "\n1,0,0,0,1,0,0,0,0,5\n", 4, "more than 9");
}

TEST(Trajectory, NonUnitQuaternionNamesItsLine) {
  expectLoadError(std::string(kHeader) + "0,0,0,0,1,0,0,0,0\n1,0,0,0,1,1,0,0,0\n", 3,
                  "unit quaternion");
  expectLoadError(std::string(kHeader) + "0,0,0,0,0,0,0,0,0\n", 2, "unit quaternion");
  expectLoadError(std::string(kHeader) + "0,0,0,0,0.99,0,0,0,0\n", 2, "unit quaternion");
}

TEST(Trajectory, NonIncreasingTimeNamesItsLine) {
  const std::string rows = std::string(kHeader) + "0,0,0,0,1,0,0,0,0\n1,0,0,0,1,0,0,0,0\n";
  expectLoadError(rows + "1,0,0,0,1,0,0,0,0\n", 4, "time");
  expectLoadError(rows + "# back in time\n0.5,0,0,0,1,0,0,0,0\n", 5, "time");
}

TEST(Trajectory, ButtonMustBeZeroOrOne) {
  const std::string rows = std::string(kHeader) + "0,0,0,0,1,0,0,0,0\n";
  expectLoadError(rows + "1,0,0,0,1,0,0,0,2\n", 3, "button");
  expectLoadError(rows + "1,0,0,0,1,0,0,0,0.5\n", 3, "button");
  expectLoadError(rows + "1,0,0,0,1,0,0,0,-1\n", 3, "button");
}

TEST(Trajectory, NonFiniteValuesNameTheirLine) {
  const std::string rows = std::string(kHeader) + "0,0,0,0,1,0,0,0,0\n";
  expectLoadError(rows + "1,nan,0,0,1,0,0,0,0\n", 3, "field 2");
  expectLoadError(rows + "NaN,0,0,0,1,0,0,0,0\n", 3, "field 1");
  expectLoadError(rows + "1,0,0,inf,1,0,0,0,0\n", 3, "field 4");
}

TEST(Trajectory, EmptyInputIsAnError) {
  expectLoadError("", 0, "header");
  expectLoadError("# only a comment\n\n", 0, "header");
  expectLoadError(kHeader, 0, "no rows");
}

TEST(Trajectory, LoadReadsAFile) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "palpa_trajectory_load.csv";
  {
    std::ofstream out(path);
    out << kHeader << "0,0,0,0,1,0,0,0,0\n1,0,0,50,1,0,0,0,1\n";
  }
  const Trajectory tr = Trajectory::load(path.string());
  ASSERT_EQ(tr.rows().size(), 2u);
  EXPECT_LT((tr.sample(0.1).pose.position - Vector3d(0, 0, 5)).norm(), 1e-12);
  // Errors in a loaded file name the file.
  {
    std::ofstream out(path);
    out << kHeader << "0,0,0,0,1,0,0,0,0\n0,0,0,50,1,0,0,0,1\n";
  }
  try {
    Trajectory::load(path.string());
    FAIL() << "no error for a repeated time";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), path.string());
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find(path.string() + ":3:"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(Trajectory, LoadOfMissingFileNamesTheFile) {
  const std::string path =
      (std::filesystem::path(::testing::TempDir()) / "palpa_no_such_trajectory.csv").string();
  std::filesystem::remove(path);
  try {
    Trajectory::load(path);
    FAIL() << "no error for a missing file";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace palpa::haptics
