// The sliding probe on the built-in sphere (radius 45 mm, centred at the origin) with the
// tissue model, as `palpa train --organ sphere` probes it: the contact sticks inside the
// friction cone, slides along the surface beyond it, and drags the tissue no further than the
// stick phase allows.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "alloc_counter.h"
#include "palpa/core/geometry_kernels.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/haptics/tool_machine.h"

namespace palpa::haptics {
namespace {

struct SphereScene {
  core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  core::MeshBvh bvh{mesh};
};

// The tissue model's probe on the sphere, glued below z = -40 as the catalog holds it.
ToolSettings tissueProbe(double mu) {
  ToolSettings t;
  t.mode = ToolMode::Probe;
  t.buildBeside = false;
  core::applyModel(core::GraspModel::Tissue, core::kTissuePoissonRatio, t.grasp);
  t.grasp.support = {true, -40.0};
  t.probeFriction = mu;
  return t;
}

DeviceState at(const Eigen::Vector3d& p) {
  DeviceState s;
  s.pose.position = p;
  return s;
}

// On the great circle through the top in the x-z plane, at arc length s [mm] from the top
// and radius r [mm].
Eigen::Vector3d onArc(double s, double r) {
  const double angle = s / 45.0;
  return r * Eigen::Vector3d(std::sin(angle), 0.0, std::cos(angle));
}

// The lattice's deformation of rest point p (trilinear in its cell), or NaN outside it.
Eigen::Vector3d deformed(const core::Grasp& grasp, const Eigen::Vector3d& p) {
  const core::Lattice& lattice = grasp.lattice();
  Eigen::Vector3d rst;
  const int cell = lattice.locate(p, rst);
  if (cell < 0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Eigen::Matrix3Xd& x = grasp.solver().positions();
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int c = 0; c < 8; ++c) {
    const double w = core::trilinearWeight(c, rst);
    out += w * x.col(lattice.cellNodes[cell][c]);
  }
  return out;
}

// The distance [mm] from q to the organ's surface as the lattice carries it: the rest mesh's
// triangles within `reach` of `near`, cut to edges of at most 0.4 mm, their corners moved
// by the lattice's trilinear embedding (what the bonds act through).
double distanceToDeformedSurface(const core::TriangleMesh& mesh, const core::Grasp& grasp,
                                 const Eigen::Vector3d& near, double reach,
                                 const Eigen::Vector3d& q) {
  double best = std::numeric_limits<double>::infinity();
  for (int t = 0; t < mesh.triangleCount(); ++t) {
    const Eigen::Vector3d a = mesh.corner(t, 0), b = mesh.corner(t, 1), c = mesh.corner(t, 2);
    if ((a - near).norm() > reach && (b - near).norm() > reach && (c - near).norm() > reach)
      continue;
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int n = std::max(1, static_cast<int>(std::ceil(longest / 0.4)));
    // A regular n x n split of the triangle in barycentric steps.
    auto point = [&](int i, int j) {
      return deformed(grasp, a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
    };
    for (int i = 0; i < n; ++i) {
      for (int j = 0; i + j < n; ++j) {
        const Eigen::Vector3d p00 = point(i, j), p10 = point(i + 1, j), p01 = point(i, j + 1);
        if (p00.allFinite() && p10.allFinite() && p01.allFinite()) {
          best = std::min(best, (core::closestPointOnTriangle(q, p00, p10, p01) - q).norm());
        }
        if (i + j + 1 < n) {
          const Eigen::Vector3d p11 = point(i + 1, j + 1);
          if (p10.allFinite() && p01.allFinite() && p11.allFinite()) {
            best = std::min(best, (core::closestPointOnTriangle(q, p10, p11, p01) - q).norm());
          }
        }
      }
    }
  }
  return best;
}

// The largest node displacement from rest [mm].
double maxNodeDrag(const core::Grasp& grasp) {
  return (grasp.solver().positions() - grasp.lattice().restPositions).colwise().norm().maxCoeff();
}

struct SweepFigures {
  double maxConeRatio = 0.0;        // max |F_t| / (mu N) over the sweep
  double meanConeRatio = 0.0;       // over the sweep's second half, where it slides throughout
  double maxProxyDistance_mm = 0;   // from the deformed surface, every 10th tick
  double maxDrag_mm = 0.0;          // of any lattice node, over the whole contact
  double slid_mm = 0.0;             // the contact's material point, from entry to the end
  double minNormal_mN = 1e300;      // over the sweep
  double cell_mm = 0.0;             // the lattice's level-0 cell
  bool probing = true;              // the contact lasted the whole sweep
  int handovers = 0;                // lattices built further along and handed over
  double maxHandoverJump_mN = 0.0;  // of |F| from the tick before a handover to its own
};

// In at arc length -30 mm to `depth` below the surface over 0.2 s, held 0.2 s, then 60 mm
// along the great circle across the top at that depth over 2 s (30 mm/s), every tick measured.
SweepFigures sweep(const SphereScene& scene, ToolMachine& tools, double depth) {
  SweepFigures f;
  const double r = 45.0 - depth;
  for (int k = 0; k <= 200; ++k) tools.update(at(onArc(-30.0, 46.0 - (1.0 + depth) * k / 200.0)));
  for (int k = 0; k < 200; ++k) tools.update(at(onArc(-30.0, r)));
  EXPECT_EQ(tools.state(), ToolState::Probing);
  EXPECT_NE(tools.grasp(), nullptr);
  if (tools.grasp() == nullptr) return f;
  const Eigen::Vector3d entry = tools.grasp()->gripPoint();
  f.cell_mm = tools.grasp()->lattice().grid.cellSize;
  const double mu = tools.settings().probeFriction;
  const int ticks = 2000;
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  double sum = 0.0;
  for (int k = 1; k <= ticks; ++k) {
    const ToolOutput out = tools.update(at(onArc(-30.0 + 60.0 * k / ticks, r)));
    if (tools.state() != ToolState::Probing) {
      f.probing = false;
      break;
    }
    const Eigen::Vector3d n = tools.contactNormal();
    const double normal = out.wrench.force.dot(n);
    const double tangential = (out.wrench.force - normal * n).norm();
    f.minNormal_mN = std::min(f.minNormal_mN, normal);
    f.maxConeRatio = std::max(f.maxConeRatio, tangential / (mu * normal));
    if (k > ticks / 2) sum += tangential / (mu * normal);
    f.maxDrag_mm = std::max(f.maxDrag_mm, maxNodeDrag(*tools.grasp()));
    if ((out.events & kBuildHandedOver) != 0) {
      ++f.handovers;
      f.maxHandoverJump_mN = std::max(f.maxHandoverJump_mN, (out.wrench.force - last).norm());
    }
    last = out.wrench.force;
    if (k % 10 == 0) {
      f.maxProxyDistance_mm =
          std::max(f.maxProxyDistance_mm,
                   distanceToDeformedSurface(scene.mesh, *tools.grasp(), tools.grasp()->gripPoint(),
                                             10.0, tools.proxy()));
    }
  }
  f.meanConeRatio = sum / (ticks / 2);
  f.slid_mm = (tools.grasp()->gripPoint() - entry).norm();
  return f;
}

void print(const char* what, const SweepFigures& f) {
  std::printf(
      "%s: max |F_t|/(mu N) %.3f (mean over the second half %.3f), proxy to surface %.3f mm, "
      "node drag %.2f mm, slid %.1f mm, min N %.0f mN (level-0 cell %.2f mm), %d handovers, "
      "largest force step at one %.1f mN\n",
      what, f.maxConeRatio, f.meanConeRatio, f.maxProxyDistance_mm, f.maxDrag_mm, f.slid_mm,
      f.minNormal_mN, f.cell_mm, f.handovers, f.maxHandoverJump_mN);
}

// The issue's figures over the whole 60 mm. The footprint stays in the lattice's finest level
// (2.5 mm cells under a 5 mm jaw) because the probe's lattice is built again further
// along as the contact slides, taking over the old one's shape and motion.
TEST(ProbeSlide, ASweepAcrossTheSphereMeetsTheIssuesFigures) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, tissueProbe(0.2));
  const SweepFigures f = sweep(scene, tools, 4.0);
  print("sweep", f);
  ASSERT_TRUE(f.probing);
  EXPECT_GT(f.minNormal_mN, 100.0);  // pressed in all the way
  // |F_t| within 10% of mu N (measured 1.001: the return mapping leaves 0.1%) ...
  EXPECT_LE(f.maxConeRatio, 1.10);
  // ... and at the cone, not below it: the contact slides rather than letting go (0.999).
  EXPECT_GT(f.meanConeRatio, 0.9);
  // The proxy on the deformed surface within 0.5 mm (0.18).
  EXPECT_LE(f.maxProxyDistance_mm, 0.5);
  // No node dragged two of the lattice's cells, the catalog's 10 mm (level 0 refines them
  // only to fit the jaw), where the sticking probe drags 45 mm (next test); measured 15.8 mm,
  // most of it the organ's own compliance on its 20 mm glued base and the 4 mm indentation.
  const double catalogCell = tools.settings().grasp.lattice.cellSize_mm;
  ASSERT_EQ(catalogCell, 10.0);
  EXPECT_LE(f.maxDrag_mm, 2.0 * catalogCell);
  // The contact's material point went along (a 60 mm arc is a 57.3 mm chord), lagging (45).
  EXPECT_GT(f.slid_mm, 40.0);
  // Handed over as it went (12 times), each without a step in the force the hand would feel
  // (5.4 mN at most, on a normal force of 130-290 mN).
  EXPECT_GE(f.handovers, 8);
  EXPECT_LT(f.maxHandoverJump_mN, 0.05 * f.minNormal_mN);
}

TEST(ProbeSlide, AStickingProbeDragsTheTissueFurtherThanTwoCells) {
  // Today's probe before the slide: infinite friction, the footprint stays where it entered.
  SphereScene scene;
  ToolMachine tools(scene.bvh, tissueProbe(std::numeric_limits<double>::infinity()));
  const SweepFigures f = sweep(scene, tools, 4.0);
  print("sticking", f);
  EXPECT_EQ(f.slid_mm, 0.0);
  EXPECT_GT(f.maxDrag_mm, 2.0 * tools.settings().grasp.lattice.cellSize_mm);
}

TEST(ProbeSlide, ASmallSidewaysMoveInsideTheConeSticks) {
  SphereScene scene;
  ToolMachine tools(scene.bvh, tissueProbe(0.2));
  const Eigen::Vector3d top(0, 0, 45.0);
  for (int k = 0; k <= 200; ++k) tools.update(at(top + Eigen::Vector3d(0, 0, 1.0 - 5.0 * k / 200)));
  for (int k = 0; k < 200; ++k) tools.update(at(top - Eigen::Vector3d(0, 0, 4.0)));
  ASSERT_EQ(tools.state(), ToolState::Probing);
  ASSERT_NE(tools.grasp(), nullptr);
  const Eigen::Vector3d point = tools.grasp()->gripPoint();
  const Eigen::Vector3d contact = tools.contactPoint();
  // 1.5 mm sideways over 0.5 s, then held 0.5 s.
  ToolOutput out;
  for (int k = 1; k <= 1000; ++k) {
    out = tools.update(at(top + Eigen::Vector3d(1.5 * std::min(1.0, k / 500.0), 0, -4.0)));
  }
  const Eigen::Vector3d n = tools.contactNormal();
  const double normal = out.wrench.force.dot(n);
  const double tangential = (out.wrench.force - normal * n).norm();
  // The tissue pulls the hand back with a real force, below the cone's mu N ...
  EXPECT_GT(tangential, 0.1 * 0.2 * normal);
  EXPECT_LT(tangential, 0.2 * normal);
  EXPECT_LT(out.wrench.force.x(), 0.0);
  // ... and the contact's material point stayed where it entered.
  EXPECT_EQ(tools.grasp()->gripPoint(), point);
  EXPECT_EQ(tools.contactPoint(), contact);
}

TEST(ProbeSlide, ASlidingSweepAllocatesNothingOnTheServoThread) {
  SphereScene scene;
  ToolSettings settings = tissueProbe(0.2);
  settings.buildBeside = true;
  ToolMachine tools(scene.bvh, settings);
  tools.update(at(onArc(-30.0, 46.0)));
  const std::size_t before = palpa::test::allocationCountOnThisThread();
  for (int k = 0; k <= 200; ++k) tools.update(at(onArc(-30.0, 46.0 - 5.0 * k / 200.0)));
  for (int k = 0; k < 5000 && tools.grasp() == nullptr; ++k) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
    tools.update(at(onArc(-30.0, 41.0)));
  }
  ASSERT_NE(tools.grasp(), nullptr);
  const Eigen::Vector3d entry = tools.grasp()->gripPoint();
  int handovers = 0;
  for (int k = 1; k <= 1000; ++k) {
    const ToolOutput out = tools.update(at(onArc(-30.0 + 30.0 * k / 1000, 41.0)));
    handovers += (out.events & kBuildHandedOver) != 0;
  }
  EXPECT_GT((tools.grasp()->gripPoint() - entry).norm(), 15.0);  // it slid
  EXPECT_GE(handovers, 2);  // and its lattice followed, built beside the loop
  EXPECT_EQ(palpa::test::allocationCountOnThisThread() - before, 0u);
}

}  // namespace
}  // namespace palpa::haptics
