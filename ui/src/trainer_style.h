#pragma once

#include <vtkInteractorStyleTrackballCamera.h>

#include <Eigen/Core>

#include "palpa/ui/organ_view.h"
#include "palpa/ui/trainer_window.h"

namespace palpa::ui {

// The trainer window's mouse and keys (kTrainerControls): the left button moves or twists
// the tool instead of the camera; the camera turns with ctrl + left and pans with the middle
// button.
class TrainerStyle : public vtkInteractorStyleTrackballCamera {
 public:
  static TrainerStyle* New();
  vtkTypeMacro(TrainerStyle, vtkInteractorStyleTrackballCamera)

      void setTargets(OrganView* view, PointerInput* input) {
    m_view = view;
    m_input = input;
  }
  bool quitRequested() const noexcept { return m_quit; }
  // World millimetres per pixel at the camera's focal point.
  double mmPerPixel() const;

  void OnLeftButtonDown() override;
  void OnLeftButtonUp() override;
  void OnMouseMove() override;
  void OnMouseWheelForward() override;
  void OnMouseWheelBackward() override;
  void OnRightButtonDown() override;
  void OnRightButtonUp() override;
  void OnChar() override;
  void OnKeyPress() override;

  static constexpr double kWheelStep_mm = 2.0;
  static constexpr double kTwist_radPerPixel = 0.01;

 private:
  enum class Drag { None, Move, Twist, Camera };
  // The camera's right, up and towards-the-viewer axes, unit.
  void viewAxes(Eigen::Vector3d& right, Eigen::Vector3d& up, Eigen::Vector3d& back) const;

  OrganView* m_view = nullptr;
  PointerInput* m_input = nullptr;
  Drag m_drag = Drag::None;
  int m_lastX = 0, m_lastY = 0;
  bool m_quit = false;
};

}  // namespace palpa::ui
