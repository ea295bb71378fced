#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace palpa::core {

// A fork-join pool for the visual-rate work (surface interpolation), never for the servo
// loop: run(n, f) calls f(begin, end) on disjoint ranges covering [0, n), one per thread,
// the calling thread taking the first, and returns when all are done.
class ParallelFor {
 public:
  explicit ParallelFor(int threads = static_cast<int>(std::thread::hardware_concurrency()));
  ~ParallelFor();
  ParallelFor(const ParallelFor&) = delete;
  ParallelFor& operator=(const ParallelFor&) = delete;

  int threads() const { return static_cast<int>(m_workers.size()) + 1; }
  void run(int count, const std::function<void(int, int)>& f);

 private:
  void work(int index);

  std::vector<std::thread> m_workers;
  std::mutex m_mutex;
  std::condition_variable m_start, m_done;
  const std::function<void(int, int)>* m_job = nullptr;
  int m_count = 0;
  long m_generation = 0;
  int m_pending = 0;
  bool m_stop = false;
};

}  // namespace palpa::core
