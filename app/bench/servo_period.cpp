// Section 6 of palpa bench: the servo loop's period while a busy renderer and the session
// recorder (SQLite, its own thread) run beside it, as in a trainer session.
#include <unistd.h>
#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "bench_sections.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/core/procedural_shapes.h"
#include "palpa/data/recorder.h"
#include "palpa/data/session_store.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"
#include "servo_run.h"

namespace palpa::app::bench {

using nlohmann::json;

std::string cycleScript(const core::TriangleMesh& mesh, double seconds, haptics::ToolMode tool) {
  Eigen::Index top = 0;
  mesh.positions().row(2).maxCoeff(&top);
  const Eigen::Vector3d p = mesh.positions().col(top);
  const int cycles = std::max(1, static_cast<int>(std::ceil(seconds / 3.0)));
  json steps = json::array();
  for (int c = 0; c < cycles; ++c) {
    if (tool == haptics::ToolMode::Probe) {
      steps.push_back({{"move_mm", {0, 0, -28}}, {"over_s", 1.4}});
      steps.push_back({{"hold_s", 0.6}});
      steps.push_back({{"move_mm", {0, 0, 28}}, {"over_s", 1.0}});
      continue;
    }
    steps.push_back({{"grasp_at_mm", {p.x(), p.y(), p.z() + 1.0}}, {"approach_s", 0.3}});
    steps.push_back({{"move_mm", {0, 0, 10}}, {"over_s", 1.0}});
    steps.push_back({{"twist_deg", 45}, {"axis", {0, 0, 1}}, {"over_s", 0.7}});
    steps.push_back({{"hold_s", 0.5}});
    steps.push_back({{"release", true}});
    steps.push_back({{"twist_deg", -45}, {"axis", {0, 0, 1}}, {"over_s", 0.2}});
    steps.push_back({{"move_mm", {0, 0, 9}}, {"over_s", 0.3}});
  }
  const json script = {{"start", {{"position_mm", {p.x(), p.y(), p.z() + 20.0}}}},
                       {"steps", steps}};
  return script.dump();
}

core::FollowedGrasp newestGrasp(const haptics::ServoLoop& loop) {
  const std::shared_ptr<const haptics::GraspModel> model = loop.latestModel();
  if (model == nullptr) return {};
  return {model->id, &model->lattice, model->marked, model};
}

std::unique_ptr<core::SurfaceFollower> startBusyRenderer(haptics::ServoLoop& loop,
                                                         const core::TriangleMesh& mesh) {
  auto follower = std::make_unique<core::SurfaceFollower>(mesh);
  follower->start(
      loop.lattice(), [&loop] { return newestGrasp(loop); }, true);
  return follower;
}

namespace {

json summaryJson(const haptics::PeriodSummary& s) {
  return {{"p50_us", s.p50_us}, {"p99_us", s.p99_us},   {"p999_us", s.p999_us},
          {"max_us", s.max_us}, {"mean_us", s.mean_us}, {"count", s.count}};
}

}  // namespace

json servoPeriod(const BenchOptions& options) {
  const double seconds = options.quick ? 2.0 : 20.0;
  const core::TriangleMesh mesh = core::makeSphere(45.0, 24);
  const core::MeshBvh bvh(mesh);
  const haptics::Trajectory trajectory = haptics::parseKeyframeScript(
      cycleScript(mesh, seconds, haptics::ToolMode::Grasp), "bench cycle");
  haptics::ScriptedDevice device(trajectory, haptics::phantomPremium15_6Dof());
  haptics::ToolSettings tools;
  tools.buildBeside = true;
  haptics::ServoLoop loop(device, bvh, tools);

  // The recorder writes into a scratch database, removed afterwards.
  const std::filesystem::path db = std::filesystem::temp_directory_path() /
                                   ("palpa_bench_" + std::to_string(::getpid()) + ".db");
  std::uint64_t recorded = 0, updates = 0;
  haptics::ServoStats stats;
  double elapsed = 0.0;
  {
    data::SessionStore store(db.string());
    data::SessionStart start;
    start.trainee = "bench";
    start.organ = "sphere";
    start.device = "scripted: PHANToM Premium 1.5 6-DOF";
    const std::int64_t session = store.beginSession(start);
    data::Recorder recorder(db.string(), session, loop.samples());
    const std::unique_ptr<core::SurfaceFollower> renderer = startBusyRenderer(loop, mesh);
    recorder.start();
    const auto t0 = std::chrono::steady_clock::now();
    loop.start();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    loop.stop();
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    renderer->stop();
    updates = renderer->updates();
    recorder.stop();
    stats = loop.stats();
    recorded = store.samples(session).size();
    store.endSession(session, "completed");
  }
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db.string() + suffix);
  return {{"seconds", elapsed},
          {"organ", "sphere"},
          {"ticks", stats.ticks},
          {"rate_hz", static_cast<double>(stats.ticks) / elapsed},
          {"period", summaryJson(stats.period)},
          {"tick_work", summaryJson(stats.busy)},
          {"missed_ticks", stats.missedTicks},
          {"ring_overflows", stats.ringOverflows},
          {"samples_recorded", recorded},
          {"samples_lost", stats.ticks - recorded},
          {"realtime_priority", stats.realtimePriority},
          {"render_surface_updates", updates}};
}

}  // namespace palpa::app::bench
