#include "palpa/ui/review_window.h"

#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSliderRepresentation2D.h>
#include <vtkSliderWidget.h>
#include <vtkTextProperty.h>

#include <chrono>
#include <string>

namespace palpa::ui {
namespace {

class ReviewStyle : public vtkInteractorStyleTrackballCamera {
 public:
  static ReviewStyle* New();
  vtkTypeMacro(ReviewStyle, vtkInteractorStyleTrackballCamera)

      ReviewTimeline* timeline = nullptr;
  OrganView* view = nullptr;
  bool quit = false;

  void OnChar() override {}
  void OnKeyPress() override {
    vtkRenderWindowInteractor* rwi = GetInteractor();
    const std::string key = rwi->GetKeySym() != nullptr ? rwi->GetKeySym() : "";
    const int step = rwi->GetShiftKey() != 0 ? 100 : 10;
    if (key == "space") {
      timeline->togglePlay();
    } else if (key == "Right") {
      timeline->step(step);
    } else if (key == "Left") {
      timeline->step(-step);
    } else if (key == "Up" || key == "plus") {
      timeline->faster();
    } else if (key == "Down" || key == "minus") {
      timeline->slower();
    } else if (key == "Home") {
      timeline->seek(timeline->start());
    } else if (key == "End") {
      timeline->seek(timeline->end());
    } else if (key == "l") {
      view->showLattice(!view->latticeShown());
    } else if (key == "q" || key == "Escape") {
      quit = true;
    }
  }
};
vtkStandardNewMacro(ReviewStyle);

struct ReviewState {
  OrganView* view = nullptr;
  ForceChart* chart = nullptr;
  ReviewTimeline* timeline = nullptr;
  const std::function<void(double)>* showTime = nullptr;
  ReviewStyle* style = nullptr;
  vtkSliderRepresentation2D* slider = nullptr;
  bool dragging = false;
  std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();
};

void showNow(ReviewState& s) {
  const double t = s.timeline->time();
  (*s.showTime)(t);
  s.chart->setCursor(t);
  if (!s.dragging) s.slider->SetValue(s.timeline->fraction());
  s.view->render();
}

void onTimer(vtkObject* caller, unsigned long, void* clientData, void*) {
  auto& s = *static_cast<ReviewState*>(clientData);
  if (s.style->quit) {
    static_cast<vtkRenderWindowInteractor*>(caller)->TerminateApp();
    return;
  }
  const std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now();
  s.timeline->advance(std::chrono::duration<double>(now - s.last).count());
  s.last = now;
  showNow(s);
}

void onSlider(vtkObject* caller, unsigned long event, void* clientData, void*) {
  auto& s = *static_cast<ReviewState*>(clientData);
  auto* widget = static_cast<vtkSliderWidget*>(caller);
  s.dragging = event != vtkCommand::EndInteractionEvent;
  s.timeline->pause();
  s.timeline->seekFraction(
      static_cast<vtkSliderRepresentation2D*>(widget->GetRepresentation())->GetValue());
}

}  // namespace

void runReviewWindow(OrganView& view, ForceChart& chart, ReviewTimeline& timeline,
                     const std::function<void(double)>& showTime, double fps) {
  view.window()->AddRenderer(chart.renderer());
  chart.renderer()->SetViewport(0.0, 0.0, 1.0, view.options().chartShare);
  vtkNew<vtkRenderWindowInteractor> interactor;
  vtkNew<ReviewStyle> style;
  style->timeline = &timeline;
  style->view = &view;
  interactor->SetInteractorStyle(style);
  interactor->SetRenderWindow(view.window());
  interactor->Initialize();

  vtkNew<vtkSliderRepresentation2D> slider;
  slider->SetMinimumValue(0.0);
  slider->SetMaximumValue(1.0);
  slider->SetValue(timeline.fraction());
  slider->ShowSliderLabelOff();
  const double y = view.options().chartShare + 0.04;
  slider->GetPoint1Coordinate()->SetCoordinateSystemToNormalizedDisplay();
  slider->GetPoint1Coordinate()->SetValue(0.08, y);
  slider->GetPoint2Coordinate()->SetCoordinateSystemToNormalizedDisplay();
  slider->GetPoint2Coordinate()->SetValue(0.92, y);
  slider->SetSliderLength(0.015);
  slider->SetTubeWidth(0.006);
  slider->GetTubeProperty()->SetColor(0.6, 0.6, 0.65);
  slider->GetSliderProperty()->SetColor(1.0, 0.7, 0.15);
  vtkNew<vtkSliderWidget> widget;
  widget->SetInteractor(interactor);
  widget->SetRepresentation(slider);
  widget->SetAnimationModeToJump();
  // On the view's renderer: enabling would pick the renderer under the last event, the chart.
  widget->SetCurrentRenderer(view.renderer());
  widget->EnabledOn();

  ReviewState state;
  state.view = &view;
  state.chart = &chart;
  state.timeline = &timeline;
  state.showTime = &showTime;
  state.style = style;
  state.slider = slider;
  vtkNew<vtkCallbackCommand> sliderMoved;
  sliderMoved->SetCallback(onSlider);
  sliderMoved->SetClientData(&state);
  widget->AddObserver(vtkCommand::InteractionEvent, sliderMoved);
  widget->AddObserver(vtkCommand::EndInteractionEvent, sliderMoved);
  vtkNew<vtkCallbackCommand> timer;
  timer->SetCallback(onTimer);
  timer->SetClientData(&state);
  interactor->AddObserver(vtkCommand::TimerEvent, timer);
  // fps <= 0: as fast as frames render (a 1 ms timer).
  interactor->CreateRepeatingTimer(
      fps > 0.0 ? static_cast<unsigned long>(std::max(1.0, 1000.0 / fps)) : 1ul);
  showNow(state);
  interactor->Start();
  widget->EnabledOff();
  view.window()->RemoveRenderer(chart.renderer());
}

}  // namespace palpa::ui
