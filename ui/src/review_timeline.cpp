#include "palpa/ui/review_timeline.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace palpa::ui {

ReviewTimeline::ReviewTimeline(std::vector<double> sampleTimes_s)
    : m_times(std::move(sampleTimes_s)) {
  if (m_times.empty()) throw std::invalid_argument("ReviewTimeline: no sample times");
  for (std::size_t i = 0; i < m_times.size(); ++i) {
    if (!std::isfinite(m_times[i])) {
      throw std::invalid_argument("ReviewTimeline: sample " + std::to_string(i) +
                                  " has a non-finite time");
    }
    if (i > 0 && m_times[i] < m_times[i - 1]) {
      throw std::invalid_argument("ReviewTimeline: sample " + std::to_string(i) + " at " +
                                  std::to_string(m_times[i]) + " s comes before sample " +
                                  std::to_string(i - 1) + " at " + std::to_string(m_times[i - 1]) +
                                  " s");
    }
  }
  m_time = m_times.front();
}

void ReviewTimeline::play() noexcept {
  if (m_time >= end()) m_time = start();
  m_playing = true;
}

void ReviewTimeline::pause() noexcept {
  m_playing = false;
}

void ReviewTimeline::togglePlay() noexcept {
  if (m_playing) {
    pause();
  } else {
    play();
  }
}

void ReviewTimeline::setSpeed(double factor) noexcept {
  if (!std::isfinite(factor)) return;
  m_speed = std::clamp(factor, kMinSpeed, kMaxSpeed);
}

void ReviewTimeline::faster() noexcept {
  setSpeed(m_speed * 2.0);
}

void ReviewTimeline::slower() noexcept {
  setSpeed(m_speed / 2.0);
}

void ReviewTimeline::seek(double time_s) noexcept {
  if (std::isnan(time_s)) return;
  // Clamping also maps +-inf onto the ends.
  m_time = std::clamp(time_s, start(), end());
}

void ReviewTimeline::seekFraction(double f) noexcept {
  if (std::isnan(f)) return;
  f = std::clamp(f, 0.0, 1.0);
  // Exact at both ends, so a slider at its stops lands on the first and last sample.
  m_time = f >= 1.0 ? end() : start() + f * (end() - start());
  m_time = std::clamp(m_time, start(), end());
}

void ReviewTimeline::step(int samples) noexcept {
  const auto last = static_cast<std::ptrdiff_t>(m_times.size()) - 1;
  const auto current = static_cast<std::ptrdiff_t>(index());
  auto target = std::clamp(current + static_cast<std::ptrdiff_t>(samples), std::ptrdiff_t{0}, last);
  if (samples < 0 && m_times[static_cast<std::size_t>(target)] == m_time) {
    // Still inside the run of equal times ending at index(): go to the sample before it.
    const auto first = std::lower_bound(m_times.begin(), m_times.end(), m_time) - m_times.begin();
    target = std::max<std::ptrdiff_t>(first - 1, 0);
  }
  m_time = m_times[static_cast<std::size_t>(target)];
}

void ReviewTimeline::advance(double wall_s) noexcept {
  if (!m_playing || !std::isfinite(wall_s) || wall_s <= 0.0) return;
  m_time += wall_s * m_speed;
  if (m_time >= end()) {
    m_time = end();
    m_playing = false;
  }
}

std::size_t ReviewTimeline::index() const noexcept {
  // The first sample after time(), minus one; time() >= start() keeps it at or past begin.
  const auto after = std::upper_bound(m_times.begin(), m_times.end(), m_time);
  return static_cast<std::size_t>(after - m_times.begin()) - 1;
}

double ReviewTimeline::fraction() const noexcept {
  const double span = end() - start();
  return span > 0.0 ? (m_time - start()) / span : 0.0;
}

}  // namespace palpa::ui
