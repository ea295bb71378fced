#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>

class vtkRenderer;

namespace palpa::ui {

// Something that happened in the session, marked on the chart at its time [s].
struct ChartEvent {
  double time_s = 0.0;
  std::string label;  // e.g. "grasp start", "force_limit"
};

// The force-vs-time chart of the review window: the force rendered to the trainee's hand and
// the force simulated in the tissue, the scenario's safe force, the session's events and a
// cursor at the view's time, so the trainee sees what they felt while they watch what they
// did. Every sample stays in the chart's table (a 10-minute session at 1 kHz is 600,000);
// beyond 4,096 samples the curves are drawn through their min/max envelope (2,048 buckets,
// peaks kept), since drawing every sample took seconds a frame. Forces are shown in N (the
// simulation works in mN; callers convert).
class ForceChart {
 public:
  ForceChart();
  ~ForceChart();
  ForceChart(const ForceChart&) = delete;
  ForceChart& operator=(const ForceChart&) = delete;

  // time [s] and force magnitudes [N]: rendered (to the hand) and simulated (in the tissue).
  // Same lengths, else std::invalid_argument. Rescales both axes to the samples.
  void setSamples(std::span<const double> time_s, std::span<const double> rendered_N,
                  std::span<const double> simulated_N);
  // A horizontal line at the scenario's safe force [N]; NaN hides it.
  void setSafeForce(double force_N);
  // Vertical marker lines at the events' times, labelled at the top of the plot.
  void setEvents(std::span<const ChartEvent> events);
  // A vertical line at the view's time [s]; NaN hides it.
  void setCursor(double time_s);

  std::size_t rows() const;  // samples the chart's table holds
  double timeAt(std::size_t row) const;
  double simulatedAt(std::size_t row) const;
  double renderedAt(std::size_t row) const;
  std::size_t eventCount() const;
  double cursor() const;
  double safeForce() const;

  // The renderer that draws the chart (a vtkContextActor in a vtkContextScene holding a
  // vtkChartXY), for embedding into a render window: the review window gives it the lower
  // viewport. The chart fills the renderer's viewport.
  vtkRenderer* renderer();

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

}  // namespace palpa::ui
