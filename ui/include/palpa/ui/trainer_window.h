#pragma once

#include <Eigen/Core>
#include <atomic>
#include <functional>

#include "palpa/ui/organ_view.h"

namespace palpa::ui {

// Where the trainer window sends the mouse and keyboard: a device such as the mouse stylus.
class PointerInput {
 public:
  virtual ~PointerInput() = default;
  virtual void moveBy(const Eigen::Vector3d& delta_mm) = 0;  // world frame
  virtual void twistBy(const Eigen::Vector3d& axis, double angle_rad) = 0;
  virtual void setGrasp(bool pressed) = 0;
  virtual bool graspPressed() const = 0;
  // Tab: the pointer drives the other hand (two mouse styluses); a hand left holds its grasp.
  virtual void switchHand() {}
};

// The trainer's controls, for the window's help line and the README:
//   left drag: move the tool in the view plane;   wheel: move it in depth
//   shift + left drag: twist it about the view axis
//   right button held, or space to toggle: grasp
//   ctrl + left drag: turn the camera;   middle drag: pan it;   l: lattice overlay;   r: reset view
//   q or Esc: quit;   Tab (two hands): the pointer drives the other hand
inline constexpr const char* kTrainerControls =
    "drag: move  wheel: depth  shift+drag: twist  right/space: grasp  "
    "ctrl+drag: camera  l: lattice  q: quit";

// Runs the window's event loop, calling `frame` about `fps` times a second on the UI thread
// until it returns false or the window is closed. `input` (may be null: a scripted device)
// receives the pointer's moves.
void runTrainerWindow(OrganView& view, PointerInput* input, const std::function<bool()>& frame,
                      double fps = 60.0);

// Shows the view as it is (the score card, at the end of a session) until a key is pressed, the
// window is closed, `seconds` pass (0: no limit), or `stop` (may be null) turns true.
void showUntilKey(OrganView& view, double seconds = 0.0, const std::atomic<bool>* stop = nullptr);

}  // namespace palpa::ui
