#pragma once

#include <cstddef>
#include <vector>

namespace palpa::ui {

// The playback clock of a recorded session in the review window: where in the session the
// view is (time() [s], on the recording's clock), whether it runs, and how fast. Pure
// bookkeeping with no VTK, so the view, the chart and the slider all read one clock and stay
// in step. The owner calls advance() with the wall time of each frame.
class ReviewTimeline {
 public:
  // sampleTimes_s: the samples' times [s], nondecreasing and finite; throws
  // std::invalid_argument otherwise or when empty. Starts paused at the first sample, speed 1.
  explicit ReviewTimeline(std::vector<double> sampleTimes_s);

  // play() at the end starts over from start(), as a media player does.
  void play() noexcept;
  void pause() noexcept;
  void togglePlay() noexcept;
  bool playing() const noexcept { return m_playing; }

  // Session seconds per wall second, clamped to [1/16, 16]; non-finite values are ignored.
  void setSpeed(double factor) noexcept;
  double speed() const noexcept { return m_speed; }
  void faster() noexcept;  // x2, clamped
  void slower() noexcept;  // /2, clamped

  // time_s [s] is clamped to [start(), end()]; NaN is ignored.
  void seek(double time_s) noexcept;
  // f in 0..1 of the span, for a slider; clamped, NaN ignored.
  void seekFraction(double f) noexcept;
  // Moves to the sample `samples` away from index(), clamped to the first and last; time()
  // becomes that sample's time. index() reports the last of equal times, so a backward step
  // that would land on the current time goes on to the sample before that run of equals
  // (otherwise step(-1) could never leave a run of duplicates).
  void step(int samples) noexcept;
  // While playing: time += wall_s * speed(); reaching end() stops exactly there and pauses.
  // Nonpositive or non-finite wall_s [s] is ignored.
  void advance(double wall_s) noexcept;

  double time() const noexcept { return m_time; }
  // The last sample at or before time() (binary search).
  std::size_t index() const noexcept;
  double start() const noexcept { return m_times.front(); }
  double end() const noexcept { return m_times.back(); }
  // (time - start) / (end - start); 0 when the session is a single instant.
  double fraction() const noexcept;
  std::size_t size() const noexcept { return m_times.size(); }

  static constexpr double kMinSpeed = 1.0 / 16.0;
  static constexpr double kMaxSpeed = 16.0;

 private:
  std::vector<double> m_times;  // [s], nondecreasing
  double m_time = 0.0;          // [s], in [start, end]
  double m_speed = 1.0;
  bool m_playing = false;
};

}  // namespace palpa::ui
