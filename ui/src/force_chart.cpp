#include "palpa/ui/force_chart.h"

#include <vtkAxis.h>
#include <vtkChartLegend.h>
#include <vtkChartXY.h>
#include <vtkContext2D.h>
#include <vtkContextActor.h>
#include <vtkContextItem.h>
#include <vtkContextScene.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPen.h>
#include <vtkPlotLine.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace palpa::ui {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

vtkSmartPointer<vtkDoubleArray> column(vtkTable* table, const char* name) {
  vtkNew<vtkDoubleArray> array;
  array->SetName(name);
  table->AddColumn(array);
  return array.Get();
}

// Copies `values` into `array`, sized to fit, in one pass (600,000 samples for a 10-minute
// session: no per-value virtual calls).
void fill(vtkDoubleArray* array, std::span<const double> values) {
  array->SetNumberOfValues(static_cast<vtkIdType>(values.size()));
  std::copy(values.begin(), values.end(), array->GetPointer(0));
  array->Modified();
}

// Curves with more samples than this are drawn through their min/max envelope. The context
// device draws a line wider than 1 px as triangles built on the CPU every frame: 600,000
// samples took seconds a frame, and an 800-px chart cannot show more than a few points per
// pixel column anyway. 2,048 buckets keep every peak up to ~2,000 px of chart width; a
// typical 8-s session at 1 kHz (8,000 samples) is drawn from 4,096 points.
constexpr std::size_t kMaxDrawnPoints = 4096;

// Fills (outTime, outForce) with what the chart draws of `force` over `time`: every sample
// when there are few, else each bucket of consecutive samples reduced to its smallest and
// largest, in time order, so peaks (what the trainee is judged on) survive the reduction.
// The points are real samples, so a tooltip reads a real value.
void drawnCurve(std::span<const double> time, std::span<const double> force,
                vtkDoubleArray* outTime, vtkDoubleArray* outForce) {
  const std::size_t n = time.size();
  if (n <= kMaxDrawnPoints) {
    fill(outTime, time);
    fill(outForce, force);
    return;
  }
  const std::size_t buckets = kMaxDrawnPoints / 2;
  outTime->SetNumberOfValues(static_cast<vtkIdType>(2 * buckets));
  outForce->SetNumberOfValues(static_cast<vtkIdType>(2 * buckets));
  double* t = outTime->GetPointer(0);
  double* f = outForce->GetPointer(0);
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t begin = b * n / buckets;
    const std::size_t end = (b + 1) * n / buckets;
    std::size_t lo = begin, hi = begin;
    for (std::size_t i = begin + 1; i < end; ++i) {
      if (force[i] < force[lo]) lo = i;
      if (force[i] > force[hi]) hi = i;
    }
    const std::size_t first = std::min(lo, hi), second = std::max(lo, hi);
    t[2 * b] = time[first];
    f[2 * b] = force[first];
    t[2 * b + 1] = time[second];
    f[2 * b + 1] = force[second];
  }
  outTime->Modified();
  outForce->Modified();
}

// The events' labels, painted over the chart at the top of the plot area. vtkPlotPoints only
// shows labels as hover tooltips, and the review is watched as much as it is clicked, so the
// labels are drawn as text, mapped through the bottom axis so they follow zoom and pan.
class PalpaChartEventLabels : public vtkContextItem {
 public:
  static PalpaChartEventLabels* New();
  void setChart(vtkChartXY* chart) { m_chart = chart; }
  void setEvents(std::vector<ChartEvent> events) {
    m_events = std::move(events);
    Modified();
  }

  bool Paint(vtkContext2D* painter) override {
    if (m_chart == nullptr || m_events.empty()) return true;
    vtkAxis* x = m_chart->GetAxis(vtkAxis::BOTTOM);
    vtkAxis* y = m_chart->GetAxis(vtkAxis::LEFT);
    const double t0 = x->GetUnscaledMinimum();
    const double t1 = x->GetUnscaledMaximum();
    if (!(t1 > t0)) return true;
    const float x0 = x->GetPoint1()[0];
    const float x1 = x->GetPoint2()[0];
    const float top = y->GetPoint2()[1];
    vtkTextProperty* text = painter->GetTextProp();
    text->SetFontSize(11);
    text->SetColor(0.3, 0.3, 0.3);
    text->SetOrientation(0.0);
    text->SetJustificationToLeft();
    text->SetVerticalJustificationToTop();
    for (std::size_t i = 0; i < m_events.size(); ++i) {
      const double t = m_events[i].time_s;
      if (!(t >= t0 && t <= t1) || m_events[i].label.empty()) continue;
      const float px = x0 + static_cast<float>((t - t0) / (t1 - t0)) * (x1 - x0);
      // Three staggered rows [px], so a grasp's start and end a fraction of a second apart
      // stay readable.
      const float py = top - 2.0f - 13.0f * static_cast<float>(i % 3);
      painter->DrawString(px + 3.0f, py, m_events[i].label);
    }
    return true;
  }

 protected:
  PalpaChartEventLabels() = default;
  ~PalpaChartEventLabels() override = default;

 private:
  PalpaChartEventLabels(const PalpaChartEventLabels&) = delete;
  void operator=(const PalpaChartEventLabels&) = delete;

  vtkChartXY* m_chart = nullptr;  // the chart this item is drawn over; owned by ForceChart
  std::vector<ChartEvent> m_events;

 public:
  // Last in the class: the macro takes no semicolon (-Wpedantic), and clang-format would
  // indent a line after it.
  vtkTypeMacro(PalpaChartEventLabels, vtkContextItem)
};

vtkStandardNewMacro(PalpaChartEventLabels);

// VTK 9.1's built-in sans font (Debian's) draws '[' and ']' as round brackets, so "time [s]"
// read "time (s)". The axis titles use DejaVu Sans Bold where the system has it (fonts-dejavu-
// core, a dependency of Debian's VTK); elsewhere they keep VTK's font.
void useBracketFont(vtkTextProperty* text) {
  constexpr const char* kDejaVuBold = "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf";
  std::error_code error;
  if (!std::filesystem::is_regular_file(kDejaVuBold, error)) return;
  text->SetFontFamily(VTK_FONT_FILE);
  text->SetFontFile(kDejaVuBold);
}

vtkSmartPointer<vtkPlotLine> addLine(vtkChartXY* chart, vtkTable* table, const char* x,
                                     const char* y, const char* label) {
  vtkNew<vtkPlotLine> line;
  line->SetInputData(table, x, y);
  line->SetLabel(label);
  chart->AddPlot(line);
  return line.Get();
}

}  // namespace

struct ForceChart::Impl {
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkContextActor> actor;
  vtkNew<vtkChartXY> chart;
  vtkNew<PalpaChartEventLabels> labels;

  vtkNew<vtkTable> samples;
  vtkSmartPointer<vtkDoubleArray> time = column(samples, "time [s]");
  vtkSmartPointer<vtkDoubleArray> rendered = column(samples, "rendered [N]");
  vtkSmartPointer<vtkDoubleArray> simulated = column(samples, "simulated [N]");

  // What the force curves draw (drawnCurve): the samples, or their envelope when many.
  vtkNew<vtkTable> renderedDrawn;
  vtkSmartPointer<vtkDoubleArray> renderedDrawnTime = column(renderedDrawn, "time [s]");
  vtkSmartPointer<vtkDoubleArray> renderedDrawnForce = column(renderedDrawn, "rendered [N]");
  vtkNew<vtkTable> simulatedDrawn;
  vtkSmartPointer<vtkDoubleArray> simulatedDrawnTime = column(simulatedDrawn, "time [s]");
  vtkSmartPointer<vtkDoubleArray> simulatedDrawnForce = column(simulatedDrawn, "simulated [N]");

  // Two rows: the line across the time axis at the safe force.
  vtkNew<vtkTable> safeTable;
  vtkSmartPointer<vtkDoubleArray> safeTime = column(safeTable, "time [s]");
  vtkSmartPointer<vtkDoubleArray> safeForceColumn = column(safeTable, "safe force [N]");

  // Two rows: bottom and top of the cursor line.
  vtkNew<vtkTable> cursorTable;
  vtkSmartPointer<vtkDoubleArray> cursorTime = column(cursorTable, "time [s]");
  vtkSmartPointer<vtkDoubleArray> cursorForce = column(cursorTable, "force [N]");

  // Two rows per event, drawn as separate segments (PolyLine off).
  vtkNew<vtkTable> eventTable;
  vtkSmartPointer<vtkDoubleArray> eventTime = column(eventTable, "time [s]");
  vtkSmartPointer<vtkDoubleArray> eventForce = column(eventTable, "force [N]");

  vtkSmartPointer<vtkPlotLine> renderedPlot;
  vtkSmartPointer<vtkPlotLine> simulatedPlot;
  vtkSmartPointer<vtkPlotLine> safePlot;
  vtkSmartPointer<vtkPlotLine> cursorPlot;
  vtkSmartPointer<vtkPlotLine> eventPlot;

  std::vector<ChartEvent> events;
  double safeForce_N = kNaN;
  double cursor_s = kNaN;
  // The axes' ranges: time [s] and force [N].
  double t0 = 0.0, t1 = 1.0, fTop = 1.0;

  Impl() {
    renderer->SetBackground(1.0, 1.0, 1.0);
    renderer->AddActor(actor);
    actor->GetScene()->AddItem(chart);
    actor->GetScene()->AddItem(labels);
    actor->GetScene()->SetRenderer(renderer);
    labels->setChart(chart);

    // Events and cursor first, so the forces draw over the markers; the cursor last of all.
    eventPlot = addLine(chart, eventTable, "time [s]", "force [N]", "events");
    eventPlot->SetPolyLine(false);
    eventPlot->GetPen()->SetColor(150, 150, 150);
    eventPlot->GetPen()->SetLineType(vtkPen::DOT_LINE);
    eventPlot->SetWidth(1.0f);
    eventPlot->SetLegendVisibility(false);
    eventPlot->SetSelectable(false);

    simulatedPlot =
        addLine(chart, simulatedDrawn, "time [s]", "simulated [N]", "simulated (tissue)");
    simulatedPlot->SetColor(230, 130, 20, 255);
    simulatedPlot->SetWidth(1.5f);
    renderedPlot = addLine(chart, renderedDrawn, "time [s]", "rendered [N]", "rendered (hand)");
    renderedPlot->SetColor(30, 90, 200, 255);
    renderedPlot->SetWidth(1.5f);
    for (vtkPlotLine* force : {simulatedPlot.Get(), renderedPlot.Get()}) {
      force->SetTooltipLabelFormat("%l: %y N at %x s");
    }

    safePlot = addLine(chart, safeTable, "time [s]", "safe force [N]", "safe force");
    safePlot->SetColor(200, 30, 30, 255);
    safePlot->GetPen()->SetLineType(vtkPen::DASH_LINE);
    safePlot->SetWidth(1.5f);
    safePlot->SetSelectable(false);

    cursorPlot = addLine(chart, cursorTable, "time [s]", "force [N]", "cursor");
    cursorPlot->SetColor(0, 0, 0, 255);
    cursorPlot->SetWidth(2.0f);
    cursorPlot->SetLegendVisibility(false);
    cursorPlot->SetSelectable(false);

    vtkAxis* x = chart->GetAxis(vtkAxis::BOTTOM);
    vtkAxis* y = chart->GetAxis(vtkAxis::LEFT);
    x->SetTitle("time [s]");
    y->SetTitle("force [N]");
    for (vtkAxis* axis : {x, y}) useBracketFont(axis->GetTitleProperties());
    // Fixed ranges, set from the samples: the cursor and event lines span the force axis and
    // must not stretch it, as autoscaling over all plots would.
    x->SetBehavior(vtkAxis::FIXED);
    y->SetBehavior(vtkAxis::FIXED);
    chart->SetShowLegend(true);
    chart->GetLegend()->SetHorizontalAlignment(vtkChartLegend::RIGHT);
    chart->GetLegend()->SetVerticalAlignment(vtkChartLegend::TOP);

    updateAll();
  }

  void updateRanges() {
    const vtkIdType n = time->GetNumberOfValues();
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    double top = 0.0;
    for (vtkIdType i = 0; i < n; ++i) {
      const double t = time->GetValue(i);
      if (std::isfinite(t)) {
        lo = std::min(lo, t);
        hi = std::max(hi, t);
      }
      for (double f : {rendered->GetValue(i), simulated->GetValue(i)}) {
        if (std::isfinite(f)) top = std::max(top, f);
      }
    }
    if (!(lo <= hi)) {
      lo = 0.0;
      hi = 1.0;
    } else if (lo == hi) {
      // A single instant: half a second either side, so it is not on the plot's edge.
      lo -= 0.5;
      hi += 0.5;
    }
    if (std::isfinite(safeForce_N)) top = std::max(top, safeForce_N);
    // 10 % headroom over the largest force, so the peak and the safe line are not on the
    // frame; 1 N when there is no force at all.
    top = top > 0.0 ? 1.1 * top : 1.0;
    t0 = lo;
    t1 = hi;
    fTop = top;
    chart->GetAxis(vtkAxis::BOTTOM)->SetUnscaledRange(t0, t1);
    chart->GetAxis(vtkAxis::LEFT)->SetUnscaledRange(0.0, fTop);
  }

  void updateSafe() {
    const bool shown = std::isfinite(safeForce_N);
    safePlot->SetVisible(shown);
    safeTime->SetNumberOfValues(2);
    safeForceColumn->SetNumberOfValues(2);
    safeTime->SetValue(0, t0);
    safeTime->SetValue(1, t1);
    safeForceColumn->SetValue(0, shown ? safeForce_N : 0.0);
    safeForceColumn->SetValue(1, shown ? safeForce_N : 0.0);
    safeTable->Modified();
  }

  void updateCursor() {
    const bool shown = std::isfinite(cursor_s);
    cursorPlot->SetVisible(shown);
    cursorTime->SetNumberOfValues(2);
    cursorForce->SetNumberOfValues(2);
    cursorTime->SetValue(0, shown ? cursor_s : t0);
    cursorTime->SetValue(1, shown ? cursor_s : t0);
    cursorForce->SetValue(0, 0.0);
    cursorForce->SetValue(1, fTop);
    cursorTable->Modified();
  }

  void updateEvents() {
    const auto n = static_cast<vtkIdType>(events.size());
    eventTime->SetNumberOfValues(2 * n);
    eventForce->SetNumberOfValues(2 * n);
    for (vtkIdType i = 0; i < n; ++i) {
      const double t = events[static_cast<std::size_t>(i)].time_s;
      eventTime->SetValue(2 * i, t);
      eventTime->SetValue(2 * i + 1, t);
      eventForce->SetValue(2 * i, 0.0);
      eventForce->SetValue(2 * i + 1, fTop);
    }
    eventPlot->SetVisible(n > 0);
    eventTable->Modified();
    labels->setEvents(events);
  }

  void updateAll() {
    updateRanges();
    updateSafe();
    updateCursor();
    updateEvents();
  }

  double at(vtkDoubleArray* array, std::size_t row) const {
    if (row >= static_cast<std::size_t>(array->GetNumberOfValues())) {
      throw std::out_of_range("ForceChart: row " + std::to_string(row) + " of " +
                              std::to_string(array->GetNumberOfValues()));
    }
    return array->GetValue(static_cast<vtkIdType>(row));
  }
};

ForceChart::ForceChart() : m_impl(std::make_unique<Impl>()) {}

ForceChart::~ForceChart() = default;

void ForceChart::setSamples(std::span<const double> time_s, std::span<const double> rendered_N,
                            std::span<const double> simulated_N) {
  if (rendered_N.size() != time_s.size() || simulated_N.size() != time_s.size()) {
    throw std::invalid_argument("ForceChart: " + std::to_string(time_s.size()) + " times, " +
                                std::to_string(rendered_N.size()) + " rendered forces and " +
                                std::to_string(simulated_N.size()) +
                                " simulated forces; they must be as many");
  }
  fill(m_impl->time, time_s);
  fill(m_impl->rendered, rendered_N);
  fill(m_impl->simulated, simulated_N);
  m_impl->samples->Modified();
  drawnCurve(time_s, rendered_N, m_impl->renderedDrawnTime, m_impl->renderedDrawnForce);
  drawnCurve(time_s, simulated_N, m_impl->simulatedDrawnTime, m_impl->simulatedDrawnForce);
  m_impl->renderedDrawn->Modified();
  m_impl->simulatedDrawn->Modified();
  m_impl->updateAll();
}

void ForceChart::setSafeForce(double force_N) {
  m_impl->safeForce_N = force_N;
  // The force axis makes room for the line.
  m_impl->updateAll();
}

void ForceChart::setEvents(std::span<const ChartEvent> events) {
  m_impl->events.assign(events.begin(), events.end());
  m_impl->updateEvents();
}

void ForceChart::setCursor(double time_s) {
  m_impl->cursor_s = time_s;
  m_impl->updateCursor();
}

std::size_t ForceChart::rows() const {
  return static_cast<std::size_t>(m_impl->samples->GetNumberOfRows());
}

double ForceChart::timeAt(std::size_t row) const {
  return m_impl->at(m_impl->time, row);
}

double ForceChart::simulatedAt(std::size_t row) const {
  return m_impl->at(m_impl->simulated, row);
}

double ForceChart::renderedAt(std::size_t row) const {
  return m_impl->at(m_impl->rendered, row);
}

std::size_t ForceChart::eventCount() const {
  return m_impl->events.size();
}

double ForceChart::cursor() const {
  return m_impl->cursor_s;
}

double ForceChart::safeForce() const {
  return m_impl->safeForce_N;
}

vtkRenderer* ForceChart::renderer() {
  return m_impl->renderer;
}

}  // namespace palpa::ui
