#include "palpa/ui/trainer_window.h"

#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCommand.h>
#include <vtkInteractorStyle.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>

#include <chrono>
#include <cmath>
#include <string>

#include "trainer_style.h"

namespace palpa::ui {

vtkStandardNewMacro(TrainerStyle);

double TrainerStyle::mmPerPixel() const {
  if (m_view == nullptr) return 0.0;
  vtkCamera* camera = m_view->renderer()->GetActiveCamera();
  const int* size = m_view->renderer()->GetSize();
  const double height = std::max(1, size[1]);
  const double pi = 3.14159265358979323846;
  return 2.0 * camera->GetDistance() * std::tan(0.5 * camera->GetViewAngle() * pi / 180.0) / height;
}

void TrainerStyle::viewAxes(Eigen::Vector3d& right, Eigen::Vector3d& up,
                            Eigen::Vector3d& back) const {
  vtkCamera* camera = m_view->renderer()->GetActiveCamera();
  double projection[3], viewUp[3];
  camera->GetDirectionOfProjection(projection);
  camera->GetViewUp(viewUp);
  back = -Eigen::Vector3d(projection[0], projection[1], projection[2]).normalized();
  const Eigen::Vector3d upGuess(viewUp[0], viewUp[1], viewUp[2]);
  right = upGuess.cross(back).normalized();
  up = back.cross(right);
}

void TrainerStyle::OnLeftButtonDown() {
  vtkRenderWindowInteractor* rwi = GetInteractor();
  m_lastX = rwi->GetEventPosition()[0];
  m_lastY = rwi->GetEventPosition()[1];
  if (rwi->GetControlKey() != 0 || m_input == nullptr) {
    m_drag = Drag::Camera;
    FindPokedRenderer(m_lastX, m_lastY);
    if (GetCurrentRenderer() != nullptr) StartRotate();
    return;
  }
  m_drag = rwi->GetShiftKey() != 0 ? Drag::Twist : Drag::Move;
}

void TrainerStyle::OnLeftButtonUp() {
  if (m_drag == Drag::Camera && GetState() == VTKIS_ROTATE) EndRotate();
  m_drag = Drag::None;
}

void TrainerStyle::OnMouseMove() {
  if (m_drag != Drag::Move && m_drag != Drag::Twist) {
    vtkInteractorStyleTrackballCamera::OnMouseMove();
    return;
  }
  const int x = GetInteractor()->GetEventPosition()[0];
  const int y = GetInteractor()->GetEventPosition()[1];
  const int dx = x - m_lastX, dy = y - m_lastY;
  m_lastX = x;
  m_lastY = y;
  Eigen::Vector3d right, up, back;
  viewAxes(right, up, back);
  if (m_drag == Drag::Move) {
    const double scale = mmPerPixel();
    const Eigen::Vector3d delta = scale * (dx * right + dy * up);
    m_input->moveBy(delta);
  } else {
    // Dragging right turns the tool clockwise as the viewer sees it.
    m_input->twistBy(back, -kTwist_radPerPixel * dx);
  }
}

void TrainerStyle::OnMouseWheelForward() {
  if (m_input == nullptr) return vtkInteractorStyleTrackballCamera::OnMouseWheelForward();
  Eigen::Vector3d right, up, back;
  viewAxes(right, up, back);
  const Eigen::Vector3d delta = -kWheelStep_mm * back;  // away from the viewer, into the scene
  m_input->moveBy(delta);
}

void TrainerStyle::OnMouseWheelBackward() {
  if (m_input == nullptr) return vtkInteractorStyleTrackballCamera::OnMouseWheelBackward();
  Eigen::Vector3d right, up, back;
  viewAxes(right, up, back);
  const Eigen::Vector3d delta = kWheelStep_mm * back;
  m_input->moveBy(delta);
}

void TrainerStyle::OnRightButtonDown() {
  if (m_input != nullptr) m_input->setGrasp(true);
}

void TrainerStyle::OnRightButtonUp() {
  if (m_input != nullptr) m_input->setGrasp(false);
}

void TrainerStyle::OnChar() {
  // The keys are handled in OnKeyPress; VTK's own (wireframe, stereo, pick...) stay off.
}

void TrainerStyle::OnKeyPress() {
  const std::string key =
      GetInteractor()->GetKeySym() != nullptr ? GetInteractor()->GetKeySym() : "";
  if (key == "space" && m_input != nullptr) {
    m_input->setGrasp(!m_input->graspPressed());
  } else if (key == "Tab" && m_input != nullptr) {
    m_input->switchHand();
  } else if (key == "l" && m_view != nullptr) {
    m_view->showLattice(!m_view->latticeShown());
  } else if (key == "r" && m_view != nullptr) {
    m_view->fitCamera();
  } else if (key == "q" || key == "Escape") {
    m_quit = true;
  }
}

namespace {

struct LoopState {
  const std::function<bool()>* frame = nullptr;
  TrainerStyle* style = nullptr;
  OrganView* view = nullptr;
};

void onTimer(vtkObject* caller, unsigned long, void* clientData, void*) {
  auto* state = static_cast<LoopState*>(clientData);
  auto* interactor = static_cast<vtkRenderWindowInteractor*>(caller);
  if (state->style->quitRequested() || !(*state->frame)()) {
    interactor->TerminateApp();
    return;
  }
  state->view->render();
}

}  // namespace

void runTrainerWindow(OrganView& view, PointerInput* input, const std::function<bool()>& frame,
                      double fps) {
  vtkNew<vtkRenderWindowInteractor> interactor;
  vtkNew<TrainerStyle> style;
  style->setTargets(&view, input);
  interactor->SetInteractorStyle(style);
  interactor->SetRenderWindow(view.window());
  interactor->Initialize();
  LoopState state{&frame, style, &view};
  vtkNew<vtkCallbackCommand> timer;
  timer->SetCallback(onTimer);
  timer->SetClientData(&state);
  interactor->AddObserver(vtkCommand::TimerEvent, timer);
  // fps <= 0: as fast as frames render (a 1 ms timer).
  interactor->CreateRepeatingTimer(
      fps > 0.0 ? static_cast<unsigned long>(std::max(1.0, 1000.0 / fps)) : 1ul);
  view.render();
  interactor->Start();
  interactor->SetRenderWindow(nullptr);
}

namespace {

// Any key or button ends the wait, but not in its first second: a key still held from the
// session (space grasps, and repeats while held) must not close the card before it is read.
class CardStyle : public vtkInteractorStyle {
 public:
  static CardStyle* New();
  vtkTypeMacro(CardStyle, vtkInteractorStyle)

      void OnKeyPress() override {
    close();
  }
  void OnLeftButtonDown() override { close(); }
  void OnChar() override {}

 private:
  void close() {
    if (std::chrono::steady_clock::now() - m_shown < std::chrono::seconds(1)) return;
    GetInteractor()->TerminateApp();
  }
  std::chrono::steady_clock::time_point m_shown = std::chrono::steady_clock::now();
};
vtkStandardNewMacro(CardStyle);

// The card's timers: `seconds` (one shot) and every 100 ms, whether `stop` was set.
struct CardWait {
  unsigned long timeoutTimer = 0;
  const std::atomic<bool>* stop = nullptr;
};

void onCardTimer(vtkObject* caller, unsigned long, void* clientData, void* callData) {
  auto* wait = static_cast<CardWait*>(clientData);
  auto* interactor = static_cast<vtkRenderWindowInteractor*>(caller);
  const int timer = callData != nullptr ? *static_cast<int*>(callData) : -1;
  const bool timedOut = wait->timeoutTimer != 0 && timer == static_cast<int>(wait->timeoutTimer);
  if (timedOut || (wait->stop != nullptr && wait->stop->load())) interactor->TerminateApp();
}

}  // namespace

void showUntilKey(OrganView& view, double seconds, const std::atomic<bool>* stop) {
  vtkNew<vtkRenderWindowInteractor> interactor;
  vtkNew<CardStyle> style;
  interactor->SetInteractorStyle(style);
  interactor->SetRenderWindow(view.window());
  interactor->Initialize();
  CardWait wait;
  wait.stop = stop;
  vtkNew<vtkCallbackCommand> timers;
  timers->SetCallback(onCardTimer);
  timers->SetClientData(&wait);
  interactor->AddObserver(vtkCommand::TimerEvent, timers);
  if (seconds > 0.0) {
    wait.timeoutTimer = static_cast<unsigned long>(
        interactor->CreateOneShotTimer(static_cast<unsigned long>(std::ceil(1000.0 * seconds))));
  }
  if (stop != nullptr) interactor->CreateRepeatingTimer(100);
  view.render();
  interactor->Start();
  interactor->SetRenderWindow(nullptr);
}

}  // namespace palpa::ui
