#include <gtest/gtest.h>
#include <vtkCamera.h>
#include <vtkCommand.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>

#include <Eigen/Geometry>
#include <cmath>

#include "palpa/core/procedural_shapes.h"
#include "palpa/ui/lattice_scene.h"
#include "trainer_style.h"

namespace palpa::ui {
namespace {

// Records what the window sends to the device.
struct RecordingInput : PointerInput {
  Eigen::Vector3d moved = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  double angle = 0.0;
  bool grasp = false;
  int moves = 0;
  void moveBy(const Eigen::Vector3d& d) override {
    moved += d;
    ++moves;
  }
  void twistBy(const Eigen::Vector3d& a, double rad) override {
    axis = a;
    angle += rad;
  }
  void setGrasp(bool pressed) override { grasp = pressed; }
  bool graspPressed() const override { return grasp; }
};

struct StyleScene {
  StyleScene() : mesh(core::makeSphere(45.0, 16)) {
    ViewOptions o;
    o.width = 400;
    o.height = 300;
    o.offscreen = true;
    view = std::make_unique<OrganView>(o);
    scene = std::make_unique<LatticeScene>(*view, mesh);
    view->fitCamera();
    view->render();
    interactor->SetRenderWindow(view->window());
    style->setTargets(view.get(), &input);
    interactor->SetInteractorStyle(style);
    style->SetCurrentRenderer(view->renderer());
  }
  void event(unsigned long id, int x, int y, int ctrl = 0, int shift = 0,
             const char* key = nullptr) {
    interactor->SetEventInformation(x, y, ctrl, shift, 0, 0, key);
    interactor->InvokeEvent(id);
  }
  Eigen::Vector3d cameraAxis(bool up) {
    double v[3];
    vtkCamera* c = view->renderer()->GetActiveCamera();
    if (up) {
      c->GetViewUp(v);
    } else {
      c->GetDirectionOfProjection(v);
    }
    return Eigen::Vector3d(v[0], v[1], v[2]).normalized();
  }
  core::TriangleMesh mesh;
  std::unique_ptr<OrganView> view;
  std::unique_ptr<LatticeScene> scene;
  vtkNew<vtkRenderWindowInteractor> interactor;
  vtkNew<TrainerStyle> style;
  RecordingInput input;
};

TEST(TrainerStyle, DraggingMovesTheToolInTheViewPlaneByThePixelScale) {
  StyleScene s;
  const double scale = s.style->mmPerPixel();
  // 300 px tall, 30 degree view angle: 2 d tan(15 deg) / 300 mm per pixel.
  const double distance = s.view->renderer()->GetActiveCamera()->GetDistance();
  EXPECT_NEAR(scale, 2.0 * distance * std::tan(15.0 * M_PI / 180.0) / 300.0, 1e-9);
  s.event(vtkCommand::LeftButtonPressEvent, 200, 150);
  s.event(vtkCommand::MouseMoveEvent, 240, 150);
  s.event(vtkCommand::MouseMoveEvent, 240, 180);
  s.event(vtkCommand::LeftButtonReleaseEvent, 240, 180);
  EXPECT_EQ(s.input.moves, 2);
  const Eigen::Vector3d up = s.cameraAxis(true);
  const Eigen::Vector3d forward = s.cameraAxis(false);
  const Eigen::Vector3d right = forward.cross(up).normalized();
  EXPECT_NEAR(s.input.moved.dot(right), 40.0 * scale, 1e-9);
  EXPECT_NEAR(s.input.moved.dot(up), 30.0 * scale, 1e-9);
  EXPECT_NEAR(s.input.moved.dot(forward), 0.0, 1e-9);
  // Moving without a button does not move the tool.
  s.event(vtkCommand::MouseMoveEvent, 300, 100);
  EXPECT_EQ(s.input.moves, 2);
}

TEST(TrainerStyle, WheelMovesInDepthShiftDragTwistsAndButtonsGrasp) {
  StyleScene s;
  const Eigen::Vector3d forward = s.cameraAxis(false);
  s.event(vtkCommand::MouseWheelForwardEvent, 200, 150);
  EXPECT_NEAR(s.input.moved.dot(forward), TrainerStyle::kWheelStep_mm, 1e-12);
  s.event(vtkCommand::MouseWheelBackwardEvent, 200, 150);
  s.event(vtkCommand::MouseWheelBackwardEvent, 200, 150);
  EXPECT_NEAR(s.input.moved.dot(forward), -TrainerStyle::kWheelStep_mm, 1e-12);

  s.event(vtkCommand::LeftButtonPressEvent, 200, 150, 0, 1);
  s.event(vtkCommand::MouseMoveEvent, 250, 150, 0, 1);
  s.event(vtkCommand::LeftButtonReleaseEvent, 250, 150, 0, 1);
  EXPECT_NEAR(s.input.angle, -50 * TrainerStyle::kTwist_radPerPixel, 1e-12);
  EXPECT_NEAR(s.input.axis.dot(-forward), 1.0, 1e-12);  // about the view axis

  s.event(vtkCommand::RightButtonPressEvent, 200, 150);
  EXPECT_TRUE(s.input.grasp);
  s.event(vtkCommand::RightButtonReleaseEvent, 200, 150);
  EXPECT_FALSE(s.input.grasp);
  s.event(vtkCommand::KeyPressEvent, 200, 150, 0, 0, "space");
  EXPECT_TRUE(s.input.grasp);
  s.event(vtkCommand::KeyPressEvent, 200, 150, 0, 0, "space");
  EXPECT_FALSE(s.input.grasp);
  EXPECT_TRUE(s.view->latticeShown());
  s.event(vtkCommand::KeyPressEvent, 200, 150, 0, 0, "l");
  EXPECT_FALSE(s.view->latticeShown());
  EXPECT_FALSE(s.style->quitRequested());
  s.event(vtkCommand::KeyPressEvent, 200, 150, 0, 0, "q");
  EXPECT_TRUE(s.style->quitRequested());
}

TEST(TrainerStyle, CtrlDragTurnsTheCameraNotTheTool) {
  StyleScene s;
  double before[3], after[3];
  s.view->renderer()->GetActiveCamera()->GetPosition(before);
  s.event(vtkCommand::LeftButtonPressEvent, 200, 150, 1, 0);
  s.event(vtkCommand::MouseMoveEvent, 260, 150, 1, 0);
  s.event(vtkCommand::LeftButtonReleaseEvent, 260, 150, 1, 0);
  s.view->renderer()->GetActiveCamera()->GetPosition(after);
  EXPECT_EQ(s.input.moves, 0);
  EXPECT_GT(std::abs(after[0] - before[0]) + std::abs(after[1] - before[1]), 1.0);
}

}  // namespace
}  // namespace palpa::ui
