#include "palpa/haptics/grasp_builder.h"

namespace palpa::haptics {

GraspBuilder::GraspBuilder(const core::MeshBvh& bvh, const core::GraspSettings& settings,
                           bool beside)
    : m_bvh(bvh), m_settings(settings), m_beside(beside) {
  if (m_beside) m_thread = std::thread([this] { run(); });
}

GraspBuilder::~GraspBuilder() {
  if (m_thread.joinable()) {
    m_stop.store(true, std::memory_order_release);
    m_wake.fetch_add(1, std::memory_order_release);
    m_wake.notify_one();
    m_thread.join();
  }
  BuildResult r;
  while (m_results.pop(&r, 1) == 1) delete r.grasp;
  freeRetired();
}

bool GraspBuilder::request(const BuildRequest& request) noexcept {
  if (!m_requests.push(request)) return false;
  // A futex wake: no lock and no allocation on this side, but a system call whenever the
  // builder is waiting, which is nearly every time (once per grasp start and per release).
  m_wake.fetch_add(1, std::memory_order_release);
  m_wake.notify_one();
  return true;
}

bool GraspBuilder::take(BuildResult& out) noexcept {
  return m_results.pop(&out, 1) == 1;
}

BuildResult GraspBuilder::buildNow(const BuildRequest& request) {
  freeRetired();
  return build(request);
}

void GraspBuilder::retire(core::Grasp* grasp) noexcept {
  if (grasp == nullptr) return;
  if (!m_beside) {
    delete grasp;
    return;
  }
  if (!m_retired.push(grasp)) return;  // 64 grasps waiting to be freed: leak one, never block
  m_wake.fetch_add(1, std::memory_order_release);
  m_wake.notify_one();
}

std::shared_ptr<const GraspModel> GraspBuilder::latestModel() const {
  const std::lock_guard<std::mutex> lock(m_modelMutex);
  return m_model;
}

BuildResult GraspBuilder::build(const BuildRequest& request) {
  BuildResult result;
  result.id = request.id;
  try {
    auto grasp = std::make_unique<core::Grasp>(m_bvh, m_settings);
    const bool anchored = request.gridAnchor.allFinite();
    const core::GraspStart start =
        grasp->begin(request.tip, anchored ? &request.gridAnchor : nullptr);
    result.status = start.status;
    result.distance_mm = start.distance_mm;
    result.build_ms = start.build_ms;
    if (start.status != core::GraspStatus::Started) return result;
    auto model = std::make_shared<GraspModel>();
    model->id = request.id;
    model->lattice = grasp->lattice();
    model->marked = start.build.marked;
    {
      const std::lock_guard<std::mutex> lock(m_modelMutex);
      m_model = std::move(model);
    }
    result.grasp = grasp.release();
  } catch (...) {  // out of memory, or anything else: the grasp fails, the thread goes on
    result.grasp = nullptr;
    result.status = core::GraspStatus::BuildFailed;
  }
  return result;
}

void GraspBuilder::run() {
  for (;;) {
    const std::uint32_t seen = m_wake.load(std::memory_order_acquire);
    freeRetired();
    BuildRequest request;
    while (m_requests.pop(&request, 1) == 1) {
      BuildResult result = build(request);
      // The servo side takes at most one build per grasp and has 16 slots: a full ring means
      // it has stopped taking, so the grasp is freed rather than lost.
      if (!m_results.push(result)) delete result.grasp;
    }
    if (m_stop.load(std::memory_order_acquire)) return;
    m_wake.wait(seen, std::memory_order_acquire);
  }
}

void GraspBuilder::freeRetired() noexcept {
  core::Grasp* grasp = nullptr;
  while (m_retired.pop(&grasp, 1) == 1) delete grasp;
}

}  // namespace palpa::haptics
