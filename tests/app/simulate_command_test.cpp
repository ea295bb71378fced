// `palpa simulate` end to end: the binary, its files and its exit codes.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "palpa/organs/mesh_loader.h"
#include "palpa_process.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using palpa::test::readJson;
using palpa::test::Result;
using palpa::test::run;

using SimulateCommand = palpa::test::CommandTest;

const char* kPull =
    "t,x,y,z,qw,qx,qy,qz,button\n"
    "0.0,0,0,51,1,0,0,0,1\n"
    "0.5,0,0,56,1,0,0,0,1\n"
    "3.0,0,0,56,1,0,0,0,1\n";

TEST_F(SimulateCommand, WritesLatticeSamplesAndTiming) {
  const std::string traj = write("pull.csv", kPull);
  const Result r =
      run("simulate --organ cube --trajectory " + traj + " --json " + path("out.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json out = readJson(path("out.json"));
  for (const char* key : {"cells", "nodes", "springs", "fixed_nodes", "cell_size_mm", "build_ms"}) {
    EXPECT_TRUE(out["lattice"].contains(key)) << key;
  }
  EXPECT_EQ(out["lattice"]["springs"].get<int>(), 28 * out["lattice"]["cells"].get<int>());
  // One sample per ms while grasping: 0 to 3 s inclusive.
  ASSERT_EQ(out["samples"].size(), 3001u);
  EXPECT_DOUBLE_EQ(out["samples"][1]["t"].get<double>(), 0.001);
  EXPECT_EQ(out["samples"][0]["force_mN"].size(), 3u);
  EXPECT_EQ(out["samples"][0]["torque_mNmm"].size(), 3u);
  EXPECT_LT(out["samples"][2000]["force_mN"][2].get<double>(), -100.0);  // pulled up, pushed down
  for (const char* key : {"p50", "p99", "max"})
    EXPECT_GT(out["timing"]["step_us"][key].get<double>(), 0.0);
}

TEST_F(SimulateCommand, TheTissueModelIsTheDefaultAndSofterThanThePapers) {
  // The same 5 mm pull of the cube: --model paper (the r0 coupling on a 4^3 region with fixed
  // faces), and the default, a 10 mm jaw on a graded lattice held by the catalog's support
  // (its bottom face), with tissue's nu.
  const std::string traj = write("pull.csv", kPull);
  ASSERT_EQ(run("simulate --organ cube --model paper --trajectory " + traj + " --json " +
                path("paper.json"))
                .exitCode,
            0);
  const Result r = run("simulate --organ cube --trajectory " + traj + " --jaw-radius 10 --json " +
                       path("jaw.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json paper = readJson(path("paper.json"));
  const json jaw = readJson(path("jaw.json"));
  EXPECT_EQ(paper["lattice"]["levels"].get<int>(), 1);
  EXPECT_GE(jaw["lattice"]["levels"].get<int>(), 2);
  EXPECT_GT(jaw["lattice"]["hanging_nodes"].get<int>(), 0);
  EXPECT_GT(jaw["lattice"]["grip_points"].get<int>(), 100);
  EXPECT_GT(jaw["lattice"]["support_points"].get<int>(), 100);
  EXPECT_GT(jaw["lattice"]["volume_modulus_kPa"].get<double>(), 0.0);
  const double paperForce = paper["samples"][2000]["force_mN"][2].get<double>();
  const double jawForce = jaw["samples"][2000]["force_mN"][2].get<double>();
  // 5 mm of a bonded 10 mm jaw on the 100 mm cube: ~126 mN/mm by the FEM reference.
  EXPECT_LT(jawForce, -0.8 * 5.0 * 126.0);
  EXPECT_GT(jawForce, -1.2 * 5.0 * 126.0);
  EXPECT_LT(paperForce, 1.5 * jawForce);  // the paper's grip drags far more tissue
}

TEST_F(SimulateCommand, ModelFlagsAreChecked) {
  const std::string traj = write("pull.csv", kPull);
  for (const std::string bad :
       {"--nu 0.5", "--nu 0.1", "--grip claw", "--boundary open", "--model fem", "--springs cubic",
        "--jaw-radius 0", "--support-below nan"}) {
    const Result r = run("simulate --organ cube --trajectory " + traj + " " + bad);
    EXPECT_NE(r.exitCode, 0) << bad;
    EXPECT_FALSE(r.output.empty()) << bad;
  }
}

// Recomputes the static force from the dumped lattice alone, with a dense Newton solve of
// the spring energy written here from the dump's definition, and compares with the force
// that the simulation reached after holding for 2.5 s.
TEST_F(SimulateCommand, DumpedLatticeIsEnoughToRecomputeTheStaticForce) {
  const std::string traj = write("pull.csv", kPull);
  // The paper's model: its dump (springs, coupling, fixed nodes) is the whole model.
  const Result r = run("simulate --organ cube --model paper --trajectory " + traj + " --json " +
                       path("out.json") + " --dump-lattice " + path("lattice.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json out = readJson(path("out.json"));
  const json dump = readJson(path("lattice.json"));
  const int n = static_cast<int>(dump["nodes"].size());
  Eigen::Matrix3Xd rest(3, n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) rest(k, i) = dump["nodes"][i][k].get<double>();
  }
  const Eigen::Vector3d shift(0, 0, 5);  // the finger moved 5 mm up, no turn
  std::vector<int> constrained(n, 0);
  for (const auto& f : dump["fixed"]) constrained[f.get<int>()] = 1;
  const int op = dump["operation_node"].get<int>();
  constrained[op] = 1;
  Eigen::Matrix3Xd x = rest;
  x.col(op) += shift;
  auto gradientAndHessian = [&](const Eigen::Matrix3Xd& p, Eigen::VectorXd& g, Eigen::MatrixXd& H) {
    g.setZero(3 * n);
    H.setZero(3 * n, 3 * n);
    double energy = 0.0;
    for (const auto& s : dump["springs"]) {
      const int i = s[0].get<int>(), j = s[1].get<int>();
      const double k = s[2].get<double>(), l0 = s[3].get<double>();
      const Eigen::Vector3d d = p.col(j) - p.col(i);
      const double l = d.norm();
      const Eigen::Vector3d u = d / l;
      energy += 0.5 * k * (l - l0) * (l - l0);
      const Eigen::Vector3d gj = k * (l - l0) * u;
      g.segment<3>(3 * j) += gj;
      g.segment<3>(3 * i) -= gj;
      const Eigen::Matrix3d block =
          k * (u * u.transpose()) +
          k * (1.0 - l0 / l) * (Eigen::Matrix3d::Identity() - u * u.transpose());
      H.block<3, 3>(3 * i, 3 * i) += block;
      H.block<3, 3>(3 * j, 3 * j) += block;
      H.block<3, 3>(3 * i, 3 * j) -= block;
      H.block<3, 3>(3 * j, 3 * i) -= block;
    }
    for (const auto& c : dump["coupling"]) {
      const int i = c[0].get<int>();
      const double h = c[1].get<double>();
      const Eigen::Vector3d anchor = rest.col(i) + shift;
      energy += 0.5 * h * (p.col(i) - anchor).squaredNorm();
      g.segment<3>(3 * i) += h * (p.col(i) - anchor);
      H.block<3, 3>(3 * i, 3 * i) += h * Eigen::Matrix3d::Identity();
    }
    return energy;
  };
  Eigen::VectorXd g;
  Eigen::MatrixXd H;
  for (int iteration = 0; iteration < 50; ++iteration) {
    gradientAndHessian(x, g, H);
    for (int i = 0; i < n; ++i) {
      if (!constrained[i]) continue;
      g.segment<3>(3 * i).setZero();
      H.block(3 * i, 0, 3, 3 * n).setZero();
      H.block(0, 3 * i, 3 * n, 3).setZero();
      H.block<3, 3>(3 * i, 3 * i).setIdentity();
    }
    if (g.norm() < 1e-10) break;
    const Eigen::VectorXd step = H.ldlt().solve(-g);
    for (int i = 0; i < n; ++i) x.col(i) += step.segment<3>(3 * i);
  }
  ASSERT_LT(g.norm(), 1e-8);
  // Force on the hand: coupling springs pulled by their nodes plus the springs on the op node.
  gradientAndHessian(x, g, H);
  Eigen::Vector3d force = g.segment<3>(3 * op);  // gradient at op = -(spring force on op)
  force = -force;
  for (const auto& c : dump["coupling"]) {
    const int i = c[0].get<int>();
    force += c[1].get<double>() * (x.col(i) - (rest.col(i) + shift));
  }
  const json& last = out["samples"].back()["force_mN"];
  const Eigen::Vector3d simulated(last[0].get<double>(), last[1].get<double>(),
                                  last[2].get<double>());
  EXPECT_GT(force.norm(), 100.0);
  EXPECT_LT((simulated - force).norm(), 0.01 * force.norm())
      << simulated.transpose() << " vs " << force.transpose();
}

TEST_F(SimulateCommand, WritesTheDeformedSurfaceAndASeries) {
  const std::string traj = write("pull.csv", kPull);
  for (const char* interp : {"coons", "coons-paper", "trilinear"}) {
    const Result r = run("simulate --organ cube --quiet --interp " + std::string(interp) +
                         " --trajectory " + traj + " --json " + path("out.json") +
                         " --surface-out " + path("final.vtp") + " --surface-every 1000");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const json out = readJson(path("out.json"));
    const json& surface = out["surface"];
    for (const char* key :
         {"vertices", "vertices_moved", "subdivided_triangles", "interp_ns_per_vertex"}) {
      EXPECT_TRUE(surface.contains(key)) << key;
    }
    EXPECT_GT(surface["vertices_moved"].get<int>(), 20);
    // The built-in cube has 10 mm triangles: the 5 mm limit of 10 mm cells splits them.
    EXPECT_GT(surface["subdivided_triangles"].get<int>(), 0);
    const palpa::core::TriangleMesh final = palpa::organs::loadMesh(path("final.vtp"));
    EXPECT_EQ(final.vertexCount(), surface["vertices"].get<int>());
    // Pulled 5 mm up at the top centre: the surface there rose by most of it.
    EXPECT_GT(final.bounds().max().z(), 53.0) << interp;
    EXPECT_LT(final.bounds().max().z(), 55.5) << interp;
    // Ticks 0, 1000, 2000 and 3000 of the 3 s run.
    for (int i = 0; i < 4; ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "final_%06d.vtp", i);
      EXPECT_TRUE(fs::exists(path(name))) << name;
    }
  }
  EXPECT_NE(run("simulate --trajectory " + traj + " --interp bicubic").exitCode, 0);
}

TEST_F(SimulateCommand, ASecondElasticGraspGivesTheSurfaceOfThatGraspAlone) {
  // The cube of 50 mm triangles (2 x 2 quads a face), which a grasp of its top subdivides:
  // one run grasps the centre, lets go, then grasps 18 mm, 12 mm off it; the other moves
  // the same way with the button up until that second grasp. Their surfaces after the
  // second pull (written at its release) must be the same file.
  auto trajectory = [](int first) {
    return "t,x,y,z,qw,qx,qy,qz,button\n"
           "0.0,0,0,51,1,0,0,0," +
           std::to_string(first) + "\n0.3,0,0,55,1,0,0,0," + std::to_string(first) +
           "\n0.6,0,0,55,1,0,0,0," + std::to_string(first) +
           "\n"
           "0.65,0,0,55,1,0,0,0,0\n"
           "1.0,18,12,51,1,0,0,0,0\n"
           "1.05,18,12,51,1,0,0,0,1\n"
           "1.35,18,12,55,1,0,0,0,1\n"
           "1.6,18,12,55,1,0,0,0,1\n"
           "1.65,18,12,55,1,0,0,0,0\n"
           "1.7,18,12,55,1,0,0,0,0\n";
  };
  auto simulate = [&](int first, const std::string& name) {
    const std::string traj = write(name + ".csv", trajectory(first));
    const Result r =
        run("simulate --organ cube --resolution 2 --quiet --trajectory " + traj +
            " --surface-out " + path(name + ".obj") + " --json " + path(name + ".json"));
    EXPECT_EQ(r.exitCode, 0) << r.output;
    std::ifstream in(path(name + ".obj"));
    std::stringstream text;
    text << in.rdbuf();
    return std::pair{text.str(), readJson(path(name + ".json"))};
  };
  const auto [twice, twiceJson] = simulate(1, "twice");
  const auto [once, onceJson] = simulate(0, "once");
  ASSERT_EQ(twiceJson["grasps"].size(), 2u);
  ASSERT_EQ(onceJson["grasps"].size(), 1u);
  EXPECT_GT(onceJson["surface"]["subdivided_triangles"].get<int>(), 50);
  for (const char* key : {"vertices", "vertices_moved", "subdivided_triangles"}) {
    EXPECT_EQ(twiceJson["surface"][key], onceJson["surface"][key]) << key;
  }
  EXPECT_GT(once.size(), 1000u);
  EXPECT_TRUE(twice == once) << "the surfaces differ";
}

TEST_F(SimulateCommand, SameInputGivesIdenticalOutput) {
  const std::string traj = write("pull.csv", kPull);
  ASSERT_EQ(
      run("simulate --organ sphere --quiet --trajectory " + traj + " --json " + path("a.json"))
          .exitCode,
      0);
  ASSERT_EQ(
      run("simulate --organ sphere --quiet --trajectory " + traj + " --json " + path("b.json"))
          .exitCode,
      0);
  json a = readJson(path("a.json"));
  json b = readJson(path("b.json"));
  EXPECT_EQ(a["samples"], b["samples"]);
}

TEST_F(SimulateCommand, UnknownFlagFails) {
  const Result r = run("simulate --trajectory x.csv --no-such-flag");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("no-such-flag"), std::string::npos) << r.output;
}

TEST_F(SimulateCommand, OutOfRangeValueFails) {
  const std::string traj = write("pull.csv", kPull);
  EXPECT_NE(run("simulate --trajectory " + traj + " --E -3").exitCode, 0);
  EXPECT_NE(run("simulate --trajectory " + traj + " --calibration magic").exitCode, 0);
}

TEST_F(SimulateCommand, MissingTrajectoryNamesTheFile) {
  const Result r = run("simulate --trajectory " + path("nowhere.csv"));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find(path("nowhere.csv")), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST_F(SimulateCommand, MalformedRowNamesFileAndLine) {
  const std::string traj =
      write("bad.csv", "t,x,y,z,qw,qx,qy,qz,button\n0,0,0,51,1,0,0,0,1\n0.1,0,zero,51,1,0,0,0,1\n");
  const Result r = run("simulate --trajectory " + traj);
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find(traj + ":3"), std::string::npos) << r.output;
}

TEST_F(SimulateCommand, NonUnitQuaternionIsRejected) {
  const std::string traj = write("q.csv", "t,x,y,z,qw,qx,qy,qz,button\n0,0,0,51,1,1,0,0,1\n");
  const Result r = run("simulate --trajectory " + traj);
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("unit quaternion"), std::string::npos) << r.output;
}

TEST_F(SimulateCommand, GraspOutOfReachIsReportedAndRecordsNothing) {
  const std::string traj =
      write("far.csv", "t,x,y,z,qw,qx,qy,qz,button\n0,0,0,80,1,0,0,0,1\n0.1,0,0,80,1,0,0,0,1\n");
  const Result r =
      run("simulate --organ sphere --trajectory " + traj + " --json " + path("o.json"));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("capture distance"), std::string::npos) << r.output;
  EXPECT_EQ(readJson(path("o.json"))["samples"].size(), 0u);
}

TEST_F(SimulateCommand, UnwritableOutputFails) {
  const std::string traj = write("pull.csv", kPull);
  const Result r =
      run("simulate --organ cube --trajectory " + traj + " --json /proc/palpa/out.json");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("/proc/palpa/out.json"), std::string::npos) << r.output;
}

}  // namespace

namespace {

TEST_F(SimulateCommand, KeyframeScriptDrivesGraspPullAndTwist) {
  const std::string script = write("s.json", R"({
    "start": {"position_mm": [0, 0, 60]},
    "steps": [
      {"grasp_at_mm": [0, 0, 46], "approach_s": 0.1},
      {"move_mm": [0, 0, 10], "over_s": 0.5},
      {"twist_deg": 30, "axis": [0, 0, 1], "over_s": 0.3},
      {"hold_s": 0.2},
      {"release": true}]})");
  const Result r =
      run("simulate --organ sphere --quiet --script " + script + " --json " + path("out.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json doc = readJson(path("out.json"));
  ASSERT_EQ(doc["grasps"].size(), 1u);
  EXPECT_EQ(doc["grasps"][0]["status"], "started");
  // Held from 0.101 s to 1.101 s: one sample per ms.
  EXPECT_NEAR(static_cast<double>(doc["samples"].size()), 1000.0, 2.0);
  const json& last = doc["samples"].back();
  EXPECT_LT(last["force_mN"][2].get<double>(), -100.0);  // holds the pull back
  // The 30 degree twist about +z is resisted: torque on the hand about -z.
  EXPECT_LT(last["torque_mNmm"][2].get<double>(), -100.0);
  const Result both = run("simulate --script " + script + " --trajectory " + script);
  EXPECT_NE(both.exitCode, 0);
  const Result none = run("simulate --organ sphere");
  EXPECT_EQ(none.exitCode, 2);
  EXPECT_NE(none.output.find("--trajectory FILE.csv or --script FILE.json"), std::string::npos);
}

}  // namespace
