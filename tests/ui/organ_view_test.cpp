#include "palpa/ui/organ_view.h"

#include <gtest/gtest.h>
#include <vtkCamera.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkWindowToImageFilter.h>

#include <unistd.h>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "palpa/core/grasp.h"
#include "palpa/core/load_error.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/core/surface_model.h"
#include "palpa/ui/lattice_scene.h"
#include "view_image.h"

namespace palpa::ui {
namespace {

ViewOptions smallView(StereoMode stereo = StereoMode::Off, bool offscreen = true) {
  ViewOptions o;
  o.width = 320;
  o.height = 256;
  o.offscreen = offscreen;
  o.stereo = stereo;
  return o;
}

core::TriangleMesh sphere() {
  return core::makeSphere(45.0, 24);
}

TEST(OrganView, WindowRendersTheOrganOnScreen) {
  OrganView view(smallView(StereoMode::Off, false));
  const core::TriangleMesh mesh = sphere();
  LatticeScene scene(view, mesh);
  view.fitCamera();
  const Image image = grab(view);
  ASSERT_EQ(image.width, 320);
  ASSERT_EQ(image.height, 256);
  // The organ's flesh colour (red above green and blue) covers the middle, not the corners.
  int flesh = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y, 0) > image.at(x, y, 1) + 40) ++flesh;
    }
  }
  EXPECT_GT(flesh, image.width * image.height / 10);
  EXPECT_GT(image.at(160, 128, 0), image.at(160, 128, 1) + 40);
  EXPECT_LT(image.at(2, 2, 0), image.at(2, 2, 1) + 40);
}

TEST(OrganView, HudPrintsForceTorqueRatesAndProgress) {
  HudState hud;
  hud.force_N = 1.234;
  hud.torque_Nmm = 12.5;
  hud.hapticRate_Hz = 998.7;
  hud.fps = 61.2;
  hud.scenario = "liver_retract";
  hud.progress = 0.456;
  hud.tool = "grasping";
  const std::string text = hudText(hud);
  EXPECT_NE(text.find("force    1.23 N"), std::string::npos) << text;
  EXPECT_NE(text.find("torque    12.5 N*mm"), std::string::npos) << text;
  EXPECT_NE(text.find("haptic    999 Hz"), std::string::npos) << text;
  EXPECT_NE(text.find("61 fps"), std::string::npos) << text;
  EXPECT_NE(text.find("liver_retract  progress  46 %"), std::string::npos) << text;
  EXPECT_NE(text.find("tool grasping"), std::string::npos) << text;
  HudState bare;
  EXPECT_EQ(hudText(bare).find("Hz"), std::string::npos);
  EXPECT_EQ(hudText(bare).find("time left"), std::string::npos);
  EXPECT_EQ(hudText(bare).find("tip to surface"), std::string::npos);
  // The task's line, its countdown and the depth gauge come first, where the eye starts.
  hud.instruction = "Grasp inside the yellow ring and pull 20 mm up, under 2.0 N, in 8 s";
  hud.timeLeft_s = 5.25;
  hud.distance_mm = 11.04;
  const std::string task = hudText(hud);
  EXPECT_EQ(task.find(hud.instruction + "\ntime left   5.2 s\ntip to surface  11.0 mm\n"), 0u)
      << task;
  hud.timeLeft_s = -1.5;
  hud.distance_mm = 3.0;
  hud.inReach = true;
  const std::string late = hudText(hud);
  EXPECT_NE(late.find("over time   1.5 s"), std::string::npos) << late;
  EXPECT_NE(late.find("tip to surface   3.0 mm  in reach: grasp"), std::string::npos) << late;
}

TEST(OrganView, AnaglyphPutsTheLeftEyeInRedAndTheRightInCyanWithAHorizontalOffset) {
  OrganView view(smallView(StereoMode::Anaglyph));
  EXPECT_EQ(view.stereo(), StereoMode::Anaglyph);
  const core::TriangleMesh mesh = sphere();
  view.setSurface(mesh, mesh.positions(), core::SurfaceModel(mesh).normals());
  view.fitCamera();
  // Only the tool, halfway to the eye: well in front of the focal point (the sphere's
  // centre), where the two eyes' views part most.
  view.setSurface(core::TriangleMesh(), Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0));
  const Image background = grab(view);
  double eye[3];
  view.renderer()->GetActiveCamera()->GetPosition(eye);
  core::Pose tip;
  tip.position = 0.5 * Eigen::Vector3d(eye[0], eye[1], eye[2]);
  view.setTool(tip, false);
  const Image image = grab(view);
  const Eigen::Vector3d red = channelBlob(image, background, 0);
  const Eigen::Vector3d green = channelBlob(image, background, 1);
  const Eigen::Vector3d blue = channelBlob(image, background, 2);
  ASSERT_GT(red.z(), 50.0);
  ASSERT_GT(blue.z(), 50.0);
  // Green and blue carry the same eye.
  EXPECT_NEAR(green.x(), blue.x(), 1.0);
  // A point nearer than the focal point appears further right to the left eye (crossed
  // disparity): red, the left eye, lies right of cyan, by several pixels; no vertical offset.
  EXPECT_GT(red.x() - blue.x(), 3.0);
  EXPECT_NEAR(red.y(), blue.y(), 1.0);
  // Mono has no offset between the channels.
  OrganView mono(smallView(StereoMode::Off));
  mono.setSurface(mesh, mesh.positions(), core::SurfaceModel(mesh).normals());
  mono.fitCamera();
  mono.setSurface(core::TriangleMesh(), Eigen::Matrix3Xd(3, 0), Eigen::Matrix3Xd(3, 0));
  const Image monoBackground = grab(mono);
  mono.setTool(tip, false);
  const Image monoImage = grab(mono);
  EXPECT_NEAR(channelBlob(monoImage, monoBackground, 0).x(),
              channelBlob(monoImage, monoBackground, 2).x(), 0.5);
}

TEST(OrganView, QuadBufferStereoFallsBackToAnaglyphWithANotice) {
  OrganView offscreen(smallView(StereoMode::CrystalEyes, true));
  EXPECT_EQ(offscreen.stereo(), StereoMode::Anaglyph);
  EXPECT_NE(offscreen.stereoNotice().find("anaglyph"), std::string::npos);
  // Xvfb offers no stereo visual, so a window falls back too.
  OrganView window(smallView(StereoMode::CrystalEyes, false));
  EXPECT_EQ(window.stereo(), StereoMode::Anaglyph);
  EXPECT_NE(window.stereoNotice().find("no quad-buffer"), std::string::npos);
  const core::TriangleMesh mesh = sphere();
  LatticeScene scene(window, mesh);
  window.fitCamera();
  EXPECT_GT(grab(window).width, 0);
}

TEST(OrganView, SideBySideAndInterlacedRender) {
  for (StereoMode mode : {StereoMode::SideBySide, StereoMode::Interlaced}) {
    OrganView view(smallView(mode));
    const core::TriangleMesh mesh = sphere();
    LatticeScene scene(view, mesh);
    view.fitCamera();
    const Image image = grab(view);
    // Side by side: an organ in each half.
    int left = 0, right = 0;
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < image.width; ++x) {
        if (image.at(x, y, 0) > image.at(x, y, 1) + 40) ++(x < image.width / 2 ? left : right);
      }
    }
    EXPECT_GT(left, 500) << stereoModeName(mode);
    EXPECT_GT(right, 500) << stereoModeName(mode);
  }
}

// A sphere grasped on top and pulled up 12 mm, for the scene tests.
struct PulledSphere {
  PulledSphere() : mesh(sphere()), bvh(mesh), grasp(bvh, settings()) {
    tip.position = Eigen::Vector3d(0, 0, 46);
    start = grasp.begin(tip);
    core::Pose pulled = tip;
    pulled.position.z() += 12.0;
    for (int k = 0; k < 3000; ++k) grasp.step(pulled);
    snapshot.positions.resize(3, grasp.lattice().nodeCount());
    grasp.snapshot(snapshot);
    snapshot.graspId = 1;
  }
  static core::GraspSettings settings() {
    core::GraspSettings s;
    s.lattice.cells = 4;
    s.lattice.cellSize_mm = 10.0;
    return s;
  }
  core::TriangleMesh mesh;
  core::MeshBvh bvh;
  core::Grasp grasp;
  core::Pose tip;
  core::GraspStart start;
  core::LatticeSnapshot snapshot;
};

TEST(LatticeScene, PulledSnapshotDiffersOnlyWhereTheOrganIsPulled) {
  PulledSphere s;
  ASSERT_EQ(s.start.status, core::GraspStatus::Started);
  OrganView view(smallView());
  view.showLattice(false);
  LatticeScene scene(view, s.mesh);
  view.fitCamera();
  const Image rest = grab(view);
  scene.show(s.snapshot, s.grasp.lattice(), s.start.build.marked);
  ASSERT_NE(scene.surface(), nullptr);
  const Image pulled = grab(view);
  // Where may pixels change? Within the lattice region (its cells, rest or pulled) widened by
  // the longest edge of a triangle touching it, projected to the screen.
  const Eigen::Matrix3Xd& rp = s.grasp.lattice().restPositions;
  Eigen::Vector3d lo = rp.rowwise().minCoeff().cwiseMin(s.snapshot.positions.rowwise().minCoeff());
  Eigen::Vector3d hi = rp.rowwise().maxCoeff().cwiseMax(s.snapshot.positions.rowwise().maxCoeff());
  lo.array() -= 12.0;
  hi.array() += 12.0;
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  vtkRenderer* renderer = view.renderer();
  for (int c = 0; c < 8; ++c) {
    renderer->SetWorldPoint((c & 1) != 0 ? hi.x() : lo.x(), (c & 2) != 0 ? hi.y() : lo.y(),
                            (c & 4) != 0 ? hi.z() : lo.z(), 1.0);
    renderer->WorldToDisplay();
    const double* d = renderer->GetDisplayPoint();
    x0 = std::min(x0, d[0]);
    x1 = std::max(x1, d[0]);
    y0 = std::min(y0, d[1]);
    y1 = std::max(y1, d[1]);
  }
  int inside = 0, outside = 0;
  for (int y = 0; y < rest.height; ++y) {
    for (int x = 0; x < rest.width; ++x) {
      int diff = 0;
      for (int c = 0; c < 3; ++c)
        diff = std::max(diff, std::abs(rest.at(x, y, c) - pulled.at(x, y, c)));
      if (diff <= 8) continue;
      if (x >= x0 - 1 && x <= x1 + 1 && y >= y0 - 1 && y <= y1 + 1) {
        ++inside;
      } else {
        ++outside;
      }
    }
  }
  EXPECT_GT(inside, 200);
  EXPECT_EQ(outside, 0);
  // Back at rest, the image is the rest image again.
  scene.showRest();
  const Image again = grab(view);
  EXPECT_EQ(again.rgb, rest.rgb);
}

// The pixels that differ by more than `threshold` in any channel between two images, and the
// bounding box of the projection of a cube of half-size `half_mm` about world point `centre`.
struct Changed {
  int inside = 0, outside = 0;
};
Changed changedAround(OrganView& view, const Image& a, const Image& b,
                      const Eigen::Vector3d& centre, double half_mm, int threshold = 8) {
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner =
        centre + half_mm * Eigen::Vector3d((c & 1) != 0 ? 1 : -1, (c & 2) != 0 ? 1 : -1,
                                           (c & 4) != 0 ? 1 : -1);
    const Eigen::Vector2d d = project(view, corner);
    x0 = std::min(x0, d.x());
    x1 = std::max(x1, d.x());
    y0 = std::min(y0, d.y());
    y1 = std::max(y1, d.y());
  }
  Changed out;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      int diff = 0;
      for (int c = 0; c < 3; ++c) diff = std::max(diff, std::abs(a.at(x, y, c) - b.at(x, y, c)));
      if (diff <= threshold) continue;
      (x >= x0 && x <= x1 && y >= y0 && y <= y1 ? out.inside : out.outside) += 1;
    }
  }
  return out;
}

// A crush where the jaws held the pulled sphere: the bruise is coloured on the deformed surface
// around that point (within the bruise's 5 mm, widened by a triangle's edge that the colour
// blends over), nowhere else; it stays with the tissue back at rest; a tear is darker and
// redder than a crush there.
TEST(LatticeScene, ABruiseColoursTheSurfaceWhereTheJawsHeldAndMovesWithIt) {
  PulledSphere s;
  OrganView view(smallView());
  view.showLattice(false);
  LatticeScene scene(view, s.mesh);
  // From above, where the grasp is: its top faces the camera.
  vtkCamera* camera = view.renderer()->GetActiveCamera();
  camera->SetFocalPoint(0.0, 0.0, 0.0);
  camera->SetPosition(0.0, -60.0, 300.0);
  camera->SetViewUp(0.0, 1.0, 0.0);
  camera->SetClippingRange(100.0, 500.0);
  scene.show(s.snapshot, s.grasp.lattice(), s.start.build.marked);
  const Image pulled = grab(view);
  // Where the jaws hold: the surface vertex nearest the pulled tip.
  const Eigen::Vector3d tip = s.tip.position + Eigen::Vector3d(0, 0, 12.0);
  const Eigen::Matrix3Xd& shown = scene.surface()->positions();
  Eigen::Index nearest = 0;
  (shown.colwise() - tip).colwise().squaredNorm().minCoeff(&nearest);
  const Eigen::Vector3d held = shown.col(nearest);
  ASSERT_GT(held.z(), 52.0);  // pulled well up from the top at 45 mm
  const Eigen::Vector3d rest = scene.restPoint(held);
  EXPECT_NEAR(rest.z(), 45.0, 1.0);  // the same tissue, at rest on the sphere's top
  Bruise crush;
  crush.at_mm = rest;
  crush.severity = 1.5;
  view.setBruises(std::span<const Bruise>(&crush, 1));
  const Image crushed = grab(view);
  const Changed moved = changedAround(view, pulled, crushed, held, 5.0 + 6.0);
  EXPECT_GT(moved.inside, 40);
  EXPECT_EQ(moved.outside, 0);
  // Purple: darker in every channel at its centre, green the most.
  const Eigen::Vector2d c = project(view, held);
  const int cx = static_cast<int>(std::lround(c.x())), cy = static_cast<int>(std::lround(c.y()));
  EXPECT_LT(crushed.at(cx, cy, 1), pulled.at(cx, cy, 1) - 30);
  EXPECT_LT(crushed.at(cx, cy, 0), pulled.at(cx, cy, 0));
  // A tear there instead: darker and redder (less green and blue for its red).
  Bruise tear = crush;
  tear.tear = true;
  view.setBruises(std::span<const Bruise>(&tear, 1));
  const Image torn = grab(view);
  EXPECT_LT(torn.at(cx, cy, 0) + torn.at(cx, cy, 1) + torn.at(cx, cy, 2),
            crushed.at(cx, cy, 0) + crushed.at(cx, cy, 1) + crushed.at(cx, cy, 2));
  EXPECT_LT(torn.at(cx, cy, 2), crushed.at(cx, cy, 2));
  // Back at rest (the grasp let go, the organ's own coarser mesh): the bruise stays, at the
  // top of the sphere where the tissue is now.
  scene.showRest();
  const Image restImage = grab(view);
  view.setBruises({});
  const Image clean = grab(view);
  const Changed atRest = changedAround(view, clean, restImage, rest, 2.0 * 6.0 + 6.0);
  EXPECT_GT(atRest.inside, 40);
  EXPECT_EQ(atRest.outside, 0);
  // The same list again changes nothing; an empty one restores the flesh exactly.
  view.setBruises(std::span<const Bruise>(&tear, 1));
  EXPECT_EQ(grab(view).rgb, restImage.rgb);
}

TEST(LatticeScene, OverlayDrawsTheLatticeAndToggles) {
  PulledSphere s;
  OrganView view(smallView());
  LatticeScene scene(view, s.mesh);
  view.fitCamera();
  scene.show(s.snapshot, s.grasp.lattice(), s.start.build.marked);
  ASSERT_TRUE(view.latticeShown());
  const Image shown = grab(view);
  view.showLattice(false);
  const Image hidden = grab(view);
  // The wireframe is cyan: many more cyan pixels (green and blue well above red) with it.
  auto cyan = [](const Image& im) {
    int n = 0;
    for (int i = 0; i < im.width * im.height; ++i) {
      if (im.rgb[3 * i + 1] > im.rgb[3 * i] + 60 && im.rgb[3 * i + 2] > im.rgb[3 * i] + 60) ++n;
    }
    return n;
  };
  EXPECT_GT(cyan(shown), 100);
  EXPECT_LT(cyan(hidden), cyan(shown) / 10);
  const LatticeOverlay overlay = makeLatticeOverlay(s.grasp.lattice());
  EXPECT_EQ(static_cast<int>(overlay.fixedNodes.size()), s.grasp.lattice().fixedCount());
  EXPECT_GT(overlay.fixedNodes.size(), 0u);
  EXPECT_EQ(overlay.operationNode, s.grasp.lattice().operationNode);
  // Each cell has 12 edges and neighbours share theirs, so between 12 and 12 * cells.
  EXPECT_GE(overlay.edges.size(), 12u);
  EXPECT_LE(overlay.edges.size(), 12u * s.grasp.lattice().cellCount());
}

// Whether a pixel within r of `at` (rounded) passes `test`: a shaft 2-3 pixels wide need not
// sit exactly on its projected axis.
template <class Test>
bool anyNear(const Image& image, const Eigen::Vector2d& at, int r, Test test) {
  const int cx = static_cast<int>(std::lround(at.x())), cy = static_cast<int>(std::lround(at.y()));
  for (int y = cy - r; y <= cy + r; ++y) {
    for (int x = cx - r; x <= cx + r; ++x) {
      if (x >= 0 && x < image.width && y >= 0 && y < image.height && test(image, x, y)) return true;
    }
  }
  return false;
}

TEST(OrganView, DrawsBothHandsToolsAndForceArrowsEachInItsOwnColours) {
  OrganView view(smallView());
  const core::TriangleMesh mesh = sphere();
  LatticeScene scene(view, mesh);
  view.fitCamera();
  // Either side of the sphere (r 45), in the background, each pushed 2 N down (a 20 mm arrow).
  core::Pose left, right;
  left.position = Eigen::Vector3d(-62.0, 0.0, -15.0);
  right.position = Eigen::Vector3d(62.0, 0.0, -15.0);
  const Eigen::Vector3d down(0.0, 0.0, -2000.0);
  view.setTool(left, false);
  view.setForce(left.position, down);
  const Image one = grab(view);
  ASSERT_EQ(view.toolTips().size(), 1u);
  view.setTool(right, false, nullptr, 1);
  view.setForce(right.position, down, 1);
  const Image two = grab(view);
  const std::vector<Eigen::Vector3d> tips = view.toolTips();
  ASSERT_EQ(tips.size(), 2u);
  EXPECT_EQ(tips[0], left.position);
  EXPECT_EQ(tips[1], right.position);

  const Eigen::Vector3d up(0.0, 0.0, 25.0), below(0.0, 0.0, -10.0);
  auto lit = [](const Image& im, int x, int y) { return im.at(x, y, 0) > 110; };
  auto brass = [](const Image& im, int x, int y) {
    return im.at(x, y, 0) > 110 && im.at(x, y, 0) > im.at(x, y, 2) + 40;
  };
  auto steel = [](const Image& im, int x, int y) {
    return im.at(x, y, 0) > 110 && std::abs(im.at(x, y, 0) - im.at(x, y, 2)) < 30;
  };
  auto magenta = [](const Image& im, int x, int y) {
    return im.at(x, y, 0) > im.at(x, y, 1) + 60 && im.at(x, y, 2) > im.at(x, y, 1) + 60;
  };
  auto green = [](const Image& im, int x, int y) {
    return im.at(x, y, 1) > im.at(x, y, 0) + 60 && im.at(x, y, 1) > im.at(x, y, 2) + 60;
  };
  // The right hand's brass shaft and magenta arrow, only once it is set.
  EXPECT_FALSE(anyNear(one, project(view, right.position + up), 3, lit));
  EXPECT_TRUE(anyNear(two, project(view, right.position + up), 2, brass));
  EXPECT_FALSE(anyNear(one, project(view, right.position + below), 3, magenta));
  EXPECT_TRUE(anyNear(two, project(view, right.position + below), 2, magenta));
  // The left's steel shaft and green arrow, in both.
  for (const Image* image : {&one, &two}) {
    EXPECT_TRUE(anyNear(*image, project(view, left.position + up), 2, steel));
    EXPECT_TRUE(anyNear(*image, project(view, left.position + below), 2, green));
    EXPECT_FALSE(anyNear(*image, project(view, left.position + up), 2, brass));
  }
}

TEST(OrganView, HudNamesBothHandsWithTheirForces) {
  HudState hud;
  hud.force_N = 1.234;
  hud.torque_Nmm = 12.5;
  hud.tool = "grasping";
  hud.right.force_N = 0.5;
  hud.right.torque_Nmm = 3.0;
  hud.right.tool = "free";
  const std::string text = hudText(hud);
  EXPECT_NE(text.find("left  force   1.23 N  torque    12.5 N*mm  grasping\n"), std::string::npos)
      << text;
  EXPECT_NE(text.find("right force   0.50 N  torque     3.0 N*mm  free"), std::string::npos)
      << text;
  EXPECT_EQ(text.find("tool grasping"), std::string::npos) << text;  // on its hand's line
  // One hand: as before, unnamed.
  hud.right = HandReadout{};
  EXPECT_EQ(hudText(hud).find("left"), std::string::npos);
  EXPECT_NE(hudText(hud).find("tool grasping"), std::string::npos);
}

TEST(OrganView, SaveImageWritesAPngAndNamesABadPath) {
  OrganView view(smallView());
  const core::TriangleMesh mesh = sphere();
  LatticeScene scene(view, mesh);
  view.fitCamera();
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("palpa_view_" + std::to_string(::getpid()) + ".png");
  view.saveImage(path.string());
  vtkNew<vtkPNGReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  int dims[3];
  reader->GetOutput()->GetDimensions(dims);
  EXPECT_EQ(dims[0], 320);
  EXPECT_EQ(dims[1], 256);
  std::filesystem::remove(path);
  try {
    view.saveImage("/nonexistent/dir/x.png");
    FAIL() << "no throw";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dir/x.png");
  }
}

}  // namespace
}  // namespace palpa::ui
