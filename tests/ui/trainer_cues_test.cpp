// What the trainer window shows a trainee besides the organ: the tool's shadow and reach, the
// task, the force bar, messages and the score card; pixels read back from a real X window's
// renderer (offscreen, on the tests' Xvfb display).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "force_bar.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/ui/lattice_scene.h"
#include "palpa/ui/organ_view.h"
#include "palpa/ui/tool_cues.h"
#include "view_image.h"

namespace palpa::ui {
namespace {

ViewOptions view(int width = 400, int height = 320) {
  ViewOptions o;
  o.width = width;
  o.height = height;
  o.offscreen = true;
  return o;
}

// An organ in an offscreen view, framed, with the cues of a 5 mm capture distance.
struct CueScene {
  explicit CueScene(core::TriangleMesh organ, ViewOptions options = view())
      : mesh(std::move(organ)), v(options), scene(v, mesh), finder(mesh, 5.0) {
    v.fitCamera();
  }
  core::TriangleMesh mesh;
  OrganView v;
  LatticeScene scene;
  ToolCueFinder finder;
};

core::Pose at(const Eigen::Vector3d& p) {
  core::Pose pose;
  pose.position = p;
  return pose;
}

// The centroid of the pixels whose red is at most 80% of the reference's and at least 8 below
// it (x, y, count): a shadow darkens the light a surface gets, however much that is.
Eigen::Vector3d darkened(const Image& image, const Image& reference) {
  double sx = 0.0, sy = 0.0, n = 0.0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const int r = image.at(x, y, 0), ref = reference.at(x, y, 0);
      if (ref - r >= 8 && r <= 0.8 * ref) {
        sx += x;
        sy += y;
        n += 1.0;
      }
    }
  }
  return {n > 0 ? sx / n : -1.0, n > 0 ? sy / n : -1.0, n};
}

TEST(ToolCues, DistanceReachAndShadowOnAFlatFace) {
  // The cube's top face is z = 50: distances and the shadow are exact there.
  const core::TriangleMesh cube = core::makeCube(100.0, 10);
  const ToolCueFinder finder(cube, 5.0);
  const ToolCues near = finder.find(Eigen::Vector3d(10.0, 5.0, 54.9));
  EXPECT_NEAR(near.distance_mm, 4.9, 1e-9);
  EXPECT_TRUE(near.inReach);
  ASSERT_TRUE(near.shadow);
  EXPECT_NEAR((near.shadowPoint - Eigen::Vector3d(10.0, 5.0, 50.0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(near.shadowNormal.z(), 1.0, 1e-9);
  EXPECT_NEAR(near.closestNormal.z(), 1.0, 1e-9);
  const ToolCues far = finder.find(Eigen::Vector3d(10.0, 5.0, 55.1));
  EXPECT_NEAR(far.distance_mm, 5.1, 1e-9);
  EXPECT_FALSE(far.inReach);
  // Beside the cube the light falls past it: no shadow on the organ, the distance to its side.
  const ToolCues beside = finder.find(Eigen::Vector3d(70.0, 0.0, 0.0));
  EXPECT_FALSE(beside.shadow);
  EXPECT_NEAR(beside.distance_mm, 20.0, 1e-9);
  EXPECT_NEAR(beside.closestNormal.x(), 1.0, 1e-9);
  // A device's NaN gives no cues at all.
  const ToolCues bad = finder.find(Eigen::Vector3d(NAN, 0.0, 0.0));
  EXPECT_FALSE(std::isfinite(bad.distance_mm));
  EXPECT_FALSE(bad.inReach);
  EXPECT_FALSE(bad.shadow);
}

TEST(TrainerCues, TheShadowFallsStraightBelowTheToolAndMovesWithIt) {
  CueScene c(core::makeSphere(45.0, 32));
  OrganView& v = c.v;
  const ToolCueFinder& finder = c.finder;
  const Image plain = grab(v);
  for (const double x : {-20.0, 15.0}) {
    // The tool well above the sphere's front, facing the camera.
    const Eigen::Vector3d tip(x, -30.0, 75.0);
    const ToolCues cues = finder.find(tip);
    ASSERT_TRUE(cues.shadow);
    v.setTool(at(tip), false, &cues);
    const Image shadowed = grab(v);
    v.setTool(at(tip), false, nullptr);
    const Image unshadowed = grab(v);
    const Eigen::Vector3d blob = darkened(shadowed, unshadowed);
    ASSERT_GT(blob.z(), 20.0) << "no shadow at x " << x;
    const Eigen::Vector2d expected = project(v, cues.shadowPoint);
    EXPECT_NEAR(blob.x(), expected.x(), 4.0) << "x " << x;
    EXPECT_NEAR(blob.y(), expected.y(), 4.0) << "x " << x;
    // Without the shadow the view is the organ and the tool only.
    EXPECT_LT(darkened(unshadowed, plain).z(), blob.z() / 4);
  }
}

TEST(TrainerCues, TheTipTurnsGreenWithinTheCaptureDistance) {
  CueScene c(core::makeCube(100.0, 10));
  OrganView& v = c.v;
  const ToolCueFinder& finder = c.finder;
  auto tipColour = [&](double height) {
    const Eigen::Vector3d tip(0.0, 0.0, 50.0 + height);
    const ToolCues cues = finder.find(tip);
    v.setTool(at(tip), false, &cues);
    const Image image = grab(v);
    const Eigen::Vector2d p = project(v, tip);
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    return Eigen::Vector3i(image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2));
  };
  const Eigen::Vector3i inReach = tipColour(4.5), outOfReach = tipColour(5.5);
  // Green within reach: green well above red and blue; beyond it the tip is light blue.
  EXPECT_GT(inReach.y(), inReach.x() + 60) << inReach.transpose();
  EXPECT_GT(inReach.y(), inReach.z() + 60) << inReach.transpose();
  EXPECT_GT(outOfReach.z(), outOfReach.x() + 40) << outOfReach.transpose();
  EXPECT_GT(outOfReach.z(), outOfReach.y()) << outOfReach.transpose();
}

TEST(TrainerCues, TheTargetMarkerAndRingAreWhereTheTaskPutsThem) {
  CueScene c(core::makeSphere(45.0, 32));
  OrganView& v = c.v;
  const Image plain = grab(v);
  TaskMarker task;
  task.target_mm = Eigen::Vector3d(45.0, 0.0, 0.0).normalized() * 45.0;
  task.target_mm = Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitY()) * task.target_mm;
  task.normal = task.target_mm.normalized();
  task.direction = task.normal;
  task.tolerance_mm = 10.0;
  task.distance_mm = 20.0;
  v.setTask(&task);
  const Image marked = grab(v);
  auto yellow = [](const Image& im, int x, int y) {
    return im.at(x, y, 0) > 200 && im.at(x, y, 1) > 170 && im.at(x, y, 2) < 90;
  };
  const Eigen::Vector2d p = project(v, task.target_mm);
  const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
  EXPECT_TRUE(yellow(marked, x, y));
  EXPECT_FALSE(yellow(plain, x, y));
  // The ring's points, a tolerance away from the target on the surface's tangent plane.
  const Eigen::Vector3d u = task.normal.cross(Eigen::Vector3d::UnitY()).normalized();
  int onRing = 0;
  for (const double a : {0.0, 1.5708, 3.1416, 4.7124}) {
    const Eigen::Vector3d q =
        task.target_mm + task.tolerance_mm * (std::cos(a) * u + std::sin(a) * task.normal.cross(u));
    const Eigen::Vector2d r = project(v, q);
    bool found = false;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        found = found || yellow(marked, static_cast<int>(std::lround(r.x())) + dx,
                                static_cast<int>(std::lround(r.y())) + dy);
      }
    }
    onRing += found;
  }
  EXPECT_GE(onRing, 3);
  // The progress fills the arrow in green from the target outwards.
  v.setTaskProgress(0.5);
  const Image half = grab(v);
  const Eigen::Vector2d quarter = project(v, task.target_mm + 5.0 * task.direction);
  const Eigen::Vector2d beyond = project(v, task.target_mm + 15.0 * task.direction);
  auto green = [](const Image& im, const Eigen::Vector2d& q) {
    const int qx = static_cast<int>(std::lround(q.x())), qy = static_cast<int>(std::lround(q.y()));
    return im.at(qx, qy, 1) > im.at(qx, qy, 0) + 80;
  };
  EXPECT_TRUE(green(half, quarter));
  EXPECT_FALSE(green(half, beyond));
  v.setTask(nullptr);
  const Image cleared = grab(v);
  EXPECT_FALSE(yellow(cleared, x, y));
}

TEST(TrainerCues, TheForceBarTurnsRedAboveTheSafeForce) {
  CueScene c(core::makeSphere(45.0, 16));
  OrganView& v = c.v;
  auto barPixel = [&](double force_N, double along) {
    HudState hud;
    hud.force_N = force_N;
    hud.safeForce_N = 2.0;
    v.setHud(hud);
    const Image image = grab(v);
    // Along the bar's middle line, `along` of its length from the left.
    const double left = ForceBar::kLeft, right = ForceBar::kRight;
    const int x = static_cast<int>(std::lround(image.width * (left + along * (right - left))));
    const int y =
        static_cast<int>(std::lround(image.height * 0.5 * (ForceBar::kBottom + ForceBar::kTop)));
    return Eigen::Vector3i(image.at(x, y, 0), image.at(x, y, 1), image.at(x, y, 2));
  };
  // Full scale is twice the safe force: 1 N fills a quarter, green; 3 N three quarters, red.
  const Eigen::Vector3i under = barPixel(1.0, 0.2), underEmpty = barPixel(1.0, 0.4);
  const Eigen::Vector3i over = barPixel(3.0, 0.6);
  EXPECT_GT(under.y(), under.x() + 80) << under.transpose();
  EXPECT_LT(underEmpty.y(), 100) << underEmpty.transpose();
  EXPECT_GT(over.x(), over.y() + 120) << over.transpose();
}

TEST(TrainerCues, TheMessageAndTheScoreCardShowAndClear) {
  CueScene c(core::makeSphere(45.0, 16), view(640, 512));
  OrganView& v = c.v;
  const Image plain = grab(v);
  auto changed = [&](const Image& image, double x0, double x1, double y0, double y1) {
    int n = 0;
    for (int y = static_cast<int>(y0 * image.height); y < y1 * image.height; ++y) {
      for (int x = static_cast<int>(x0 * image.width); x < x1 * image.width; ++x) {
        n += std::abs(image.at(x, y, 0) - plain.at(x, y, 0)) > 30;
      }
    }
    return n;
  };
  v.setMessage("too far: 11 mm");
  const Image message = grab(v);
  EXPECT_GT(changed(message, 0.3, 0.7, 0.15, 0.3), 500);
  v.setMessage("");
  EXPECT_EQ(changed(grab(v), 0.3, 0.7, 0.15, 0.3), 0);
  v.setScoreCard("liver_retract: score 90.0 / 100\ncompletion 40.0 / 40.0\nforce 25.0 / 25.0");
  const Image card = grab(v);
  // The panel covers the middle of the organ in its dark blue-grey.
  const int cx = card.width / 2, cy = card.height / 2;
  EXPECT_LT(card.at(cx, cy, 0), 90);
  EXPECT_GT(plain.at(cx, cy, 0), 150);
  v.setScoreCard("");
  EXPECT_GT(grab(v).at(cx, cy, 0), 150);
}

TEST(TrainerCues, TheTrayLiesAtTheSupportsHeight) {
  CueScene c(core::makeSphere(45.0, 16));
  OrganView& v = c.v;
  const Image plain = grab(v);
  v.setSupport(-40.0);
  const Image tray = grab(v);
  // In front of the sphere's foot, on the tray's plane, the view turns from the background's
  // blue-grey to the tray's grey, and back when the tray is taken away.
  auto pixel = [&](const Image& im, const Eigen::Vector3d& p) {
    const Eigen::Vector2d q = project(v, p);
    const int x = static_cast<int>(std::lround(q.x())), y = static_cast<int>(std::lround(q.y()));
    EXPECT_TRUE(x >= 0 && x < im.width && y >= 0 && y < im.height) << x << ", " << y;
    if (x < 0 || x >= im.width || y < 0 || y >= im.height) return Eigen::Vector3i(-1, -1, -1);
    return Eigen::Vector3i(im.at(x, y, 0), im.at(x, y, 1), im.at(x, y, 2));
  };
  const Eigen::Vector3d onTray(25.0, -35.0, -40.0);
  const Eigen::Vector3i before = pixel(plain, onTray), after = pixel(tray, onTray);
  EXPECT_GT((after - before).cwiseAbs().maxCoeff(), 10)
      << before.transpose() << " / " << after.transpose();
  EXPECT_LT(std::abs(after.x() - after.z()), 25) << after.transpose();  // grey, not blue
  v.setSupport(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(pixel(grab(v), onTray), before);
}

}  // namespace
}  // namespace palpa::ui
