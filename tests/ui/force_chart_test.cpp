#include "palpa/ui/force_chart.h"

#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace palpa::ui {
namespace {

struct Forces {
  std::vector<double> time_s, rendered_N, simulated_N;
};

// n samples at 1 kHz: a rendered force rising to 2 N over the session and a simulated one
// half a newton above it, so every value is distinct and checkable.
Forces rampForces(std::size_t n) {
  Forces f;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * 1e-3;
    f.time_s.push_back(t);
    f.rendered_N.push_back(2.0 * static_cast<double>(i) / static_cast<double>(n));
    f.simulated_N.push_back(0.5 + 2.0 * static_cast<double>(i) / static_cast<double>(n));
  }
  return f;
}

// The chart rendered alone in an offscreen window of 800x300 pixels, grabbed as RGB bytes.
class ChartWindow {
 public:
  explicit ChartWindow(ForceChart& chart) {
    m_window->SetOffScreenRendering(1);
    m_window->SetSize(800, 300);
    m_window->AddRenderer(chart.renderer());
  }

  std::vector<unsigned char> render() {
    m_window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(m_window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkUnsignedCharArray* pixels =
        vtkUnsignedCharArray::SafeDownCast(grab->GetOutput()->GetPointData()->GetScalars());
    return {pixels->GetPointer(0), pixels->GetPointer(0) + pixels->GetNumberOfValues()};
  }

 private:
  vtkNew<vtkRenderWindow> m_window;
};

std::size_t nonWhitePixels(const std::vector<unsigned char>& rgb) {
  std::size_t count = 0;
  for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
    if (rgb[i] != 255 || rgb[i + 1] != 255 || rgb[i + 2] != 255) {
      ++count;
    }
  }
  return count;
}

std::size_t differingPixels(const std::vector<unsigned char>& a,
                            const std::vector<unsigned char>& b) {
  std::size_t count = 0;
  for (std::size_t i = 0; i + 2 < a.size() && i + 2 < b.size(); i += 3) {
    if (a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2]) {
      ++count;
    }
  }
  return count;
}

}  // namespace

TEST(ForceChart, TableHoldsEverySampleGiven) {
  const Forces f = rampForces(8000);
  ForceChart chart;
  EXPECT_EQ(chart.rows(), 0u);
  chart.setSamples(f.time_s, f.rendered_N, f.simulated_N);
  ASSERT_EQ(chart.rows(), 8000u);
  for (std::size_t row : {0u, 1u, 4000u, 7999u}) {
    EXPECT_DOUBLE_EQ(chart.timeAt(row), f.time_s[row]);
    EXPECT_DOUBLE_EQ(chart.renderedAt(row), f.rendered_N[row]);
    EXPECT_DOUBLE_EQ(chart.simulatedAt(row), f.simulated_N[row]);
  }
  EXPECT_DOUBLE_EQ(chart.timeAt(4000), 4.0);
  EXPECT_DOUBLE_EQ(chart.simulatedAt(4000), 1.5);
  EXPECT_THROW(chart.timeAt(8000), std::out_of_range);
  // New samples replace the old.
  const Forces shorter = rampForces(10);
  chart.setSamples(shorter.time_s, shorter.rendered_N, shorter.simulated_N);
  EXPECT_EQ(chart.rows(), 10u);
  EXPECT_DOUBLE_EQ(chart.renderedAt(9), 1.8);
}

TEST(ForceChart, KeepsTheSixHundredThousandSamplesOfATenMinuteSession) {
  const Forces f = rampForces(600'000);
  ForceChart chart;
  chart.setSamples(f.time_s, f.rendered_N, f.simulated_N);
  ASSERT_EQ(chart.rows(), 600'000u);
  EXPECT_DOUBLE_EQ(chart.timeAt(599'999), 599.999);
  EXPECT_DOUBLE_EQ(chart.renderedAt(300'000), 1.0);
  EXPECT_DOUBLE_EQ(chart.simulatedAt(599'999), f.simulated_N.back());
  ChartWindow window(chart);
  const std::vector<unsigned char> ramp = window.render();
  EXPECT_GT(nonWhitePixels(ramp), 1000u);

  // One sample in 600,000 spiking to 2.4 N (within the axis the ramp already sets, 0..2.75 N)
  // still reaches the screen: the drawn envelope keeps every bucket's largest value.
  Forces spiked = f;
  spiked.rendered_N[123'457] = 2.4;
  chart.setSamples(spiked.time_s, spiked.rendered_N, spiked.simulated_N);
  EXPECT_DOUBLE_EQ(chart.renderedAt(123'457), 2.4);
  // A line from ~0.4 N up to 2.4 N and back: ~150 px tall in a ~230-px plot.
  EXPECT_GT(differingPixels(ramp, window.render()), 100u);
}

TEST(ForceChart, MismatchedLengthsThrowAndKeepTheOldSamples) {
  const Forces f = rampForces(100);
  ForceChart chart;
  chart.setSamples(f.time_s, f.rendered_N, f.simulated_N);
  const std::vector<double> short_N(99, 1.0);
  EXPECT_THROW(chart.setSamples(f.time_s, short_N, f.simulated_N), std::invalid_argument);
  EXPECT_THROW(chart.setSamples(f.time_s, f.rendered_N, short_N), std::invalid_argument);
  EXPECT_THROW(chart.setSamples(short_N, f.rendered_N, f.simulated_N), std::invalid_argument);
  EXPECT_EQ(chart.rows(), 100u);
}

TEST(ForceChart, CountsEventsAndRemembersCursorAndSafeForce) {
  ForceChart chart;
  EXPECT_EQ(chart.eventCount(), 0u);
  EXPECT_TRUE(std::isnan(chart.cursor()));
  EXPECT_TRUE(std::isnan(chart.safeForce()));
  const std::vector<ChartEvent> events = {
      {1.2, "grasp start"}, {3.4, "grasp end"}, {5.0, "force_limit"}};
  chart.setEvents(events);
  EXPECT_EQ(chart.eventCount(), 3u);
  chart.setEvents({});
  EXPECT_EQ(chart.eventCount(), 0u);
  chart.setCursor(2.25);
  EXPECT_DOUBLE_EQ(chart.cursor(), 2.25);
  chart.setSafeForce(3.0);
  EXPECT_DOUBLE_EQ(chart.safeForce(), 3.0);
}

TEST(ForceChart, RendersAndTheCursorMovesPixels) {
  const Forces f = rampForces(8000);
  ForceChart chart;
  chart.setSamples(f.time_s, f.rendered_N, f.simulated_N);
  chart.setSafeForce(2.2);
  const std::vector<ChartEvent> events = {{1.2, "grasp start"}, {6.5, "force_limit"}};
  chart.setEvents(events);
  chart.setCursor(2.0);
  ChartWindow window(chart);
  const std::vector<unsigned char> atTwo = window.render();
  ASSERT_EQ(atTwo.size(), 800u * 300u * 3u);
  // Axes, titles, legend and two force curves across 800 px: well over a thousand pixels.
  EXPECT_GT(nonWhitePixels(atTwo), 1000u);

  chart.setCursor(5.0);
  const std::vector<unsigned char> atFive = window.render();
  // The 2-px line leaves one column and appears at another, over most of the plot's height.
  EXPECT_GT(differingPixels(atTwo, atFive), 200u);

  // The same cursor renders the same image: the difference above is the cursor's.
  chart.setCursor(2.0);
  EXPECT_EQ(differingPixels(atTwo, window.render()), 0u);
  // Hidden cursor: different again.
  chart.setCursor(std::numeric_limits<double>::quiet_NaN());
  EXPECT_GT(differingPixels(atTwo, window.render()), 100u);
}

TEST(ForceChart, SafeForceLineAndEventsDrawPixels) {
  const Forces f = rampForces(8000);
  ForceChart chart;
  chart.setSamples(f.time_s, f.rendered_N, f.simulated_N);
  ChartWindow window(chart);
  const std::vector<unsigned char> plain = window.render();
  chart.setSafeForce(1.0);
  const std::vector<unsigned char> withSafe = window.render();
  EXPECT_GT(differingPixels(plain, withSafe), 200u);
  chart.setSafeForce(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(differingPixels(plain, window.render()), 0u);
  const std::vector<ChartEvent> events = {{4.0, "grasp start"}};
  chart.setEvents(events);
  EXPECT_GT(differingPixels(plain, window.render()), 100u);
}

}  // namespace palpa::ui
