#include "palpa/core/parallel_for.h"

#include <algorithm>

namespace palpa::core {

ParallelFor::ParallelFor(int threads) {
  for (int i = 1; i < std::max(1, threads); ++i) m_workers.emplace_back([this, i] { work(i); });
}

ParallelFor::~ParallelFor() {
  {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_stop = true;
  }
  m_start.notify_all();
  for (std::thread& t : m_workers) t.join();
}

void ParallelFor::run(int count, const std::function<void(int, int)>& f) {
  const int parts = threads();
  if (parts == 1 || count < 2 * parts) {
    f(0, count);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_job = &f;
    m_count = count;
    m_pending = parts - 1;
    ++m_generation;
  }
  m_start.notify_all();
  f(0, count / parts);
  std::unique_lock<std::mutex> lock(m_mutex);
  m_done.wait(lock, [this] { return m_pending == 0; });
  m_job = nullptr;
}

void ParallelFor::work(int index) {
  long seen = 0;
  for (;;) {
    const std::function<void(int, int)>* job = nullptr;
    int count = 0;
    {
      std::unique_lock<std::mutex> lock(m_mutex);
      m_start.wait(lock, [&] { return m_stop || m_generation != seen; });
      if (m_stop) return;
      seen = m_generation;
      job = m_job;
      count = m_count;
    }
    const int parts = threads();
    (*job)(static_cast<int>(static_cast<long>(count) * index / parts),
           static_cast<int>(static_cast<long>(count) * (index + 1) / parts));
    {
      std::lock_guard<std::mutex> lock(m_mutex);
      --m_pending;
    }
    m_done.notify_one();
  }
}

}  // namespace palpa::core
