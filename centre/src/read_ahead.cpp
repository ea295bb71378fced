#include "palpa/centre/read_ahead.h"

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace palpa::centre {
namespace {

// What the reader's thread and the caller share.
struct Ring {
  explicit Ring(std::size_t depth) : slots(depth) {}

  std::vector<std::vector<core::ServoSample>> slots;
  std::mutex mutex;  // guards everything below; a slot's contents are its writer's or reader's
  std::condition_variable changed;
  std::size_t filled = 0;  // pieces the reader has put in, ever
  std::size_t taken = 0;   // pieces handed on, ever
  bool done = false;       // the reader has returned
  bool stop = false;       // the caller has given up
  std::exception_ptr failure;
};

struct Stopped {};

void produce(const SampleFeed& read, Ring& ring) {
  try {
    read([&](std::span<const core::ServoSample> piece) {
      std::unique_lock<std::mutex> lock(ring.mutex);
      ring.changed.wait(lock,
                        [&] { return ring.filled - ring.taken < ring.slots.size() || ring.stop; });
      if (ring.stop) throw Stopped{};
      std::vector<core::ServoSample>& slot = ring.slots[ring.filled % ring.slots.size()];
      lock.unlock();  // the caller is not in this slot until it is counted filled
      slot.assign(piece.begin(), piece.end());
      lock.lock();
      ++ring.filled;
      ring.changed.notify_all();
    });
  } catch (const Stopped&) {
  } catch (...) {
    const std::lock_guard<std::mutex> lock(ring.mutex);
    ring.failure = std::current_exception();
  }
  const std::lock_guard<std::mutex> lock(ring.mutex);
  ring.done = true;
  ring.changed.notify_all();
}

}  // namespace

void readAhead(const SampleFeed& read, std::size_t depth, const SampleTake& take) {
  Ring ring(depth > 0 ? depth : 1);
  std::thread reader([&] { produce(read, ring); });
  try {
    for (std::size_t next = 0;; ++next) {
      const std::vector<core::ServoSample>* slot = nullptr;
      {
        std::unique_lock<std::mutex> lock(ring.mutex);
        ring.changed.wait(lock, [&] { return ring.filled > next || ring.done; });
        if (ring.filled <= next) break;  // the reader is done and every piece is taken
        slot = &ring.slots[next % ring.slots.size()];
      }
      take(*slot);
      const std::lock_guard<std::mutex> lock(ring.mutex);
      ring.taken = next + 1;
      ring.changed.notify_all();
    }
  } catch (...) {
    {
      const std::lock_guard<std::mutex> lock(ring.mutex);
      ring.stop = true;
      ring.changed.notify_all();
    }
    reader.join();
    throw;
  }
  reader.join();
  if (ring.failure) std::rethrow_exception(ring.failure);
}

}  // namespace palpa::centre
