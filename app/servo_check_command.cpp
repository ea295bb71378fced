#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "bench/servo_run.h"
#include "commands.h"
#include "json_file.h"
#include "organ_options.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"

namespace palpa::app {
namespace {

using nlohmann::json;

struct ServoCheckOptions {
  double seconds = 5.0;
  std::string organ = "sphere";
  core::GraspModel model = core::GraspModel::Tissue;
  MeshSourceOptions source;
  std::string script;
  std::string device = "premium";
  haptics::ToolMode tool = haptics::ToolMode::Grasp;
  bool render = false;
  bool inlineBuild = false;
  std::string jsonPath;
};

json summaryJson(const haptics::PeriodSummary& s) {
  return {{"p50", s.p50_us}, {"p99", s.p99_us},   {"p999", s.p999_us},
          {"max", s.max_us}, {"mean", s.mean_us}, {"count", s.count}};
}

struct Recording {
  std::uint64_t samples = 0;
  std::uint64_t gaps = 0;  // tick numbers skipped between consecutive samples
  std::uint64_t grasps = 0;
  std::uint64_t missedGrasps = 0;
  std::vector<int> handoverTicks;  // ticks spent in Building per build
  std::map<std::string, std::uint64_t> safety;
  double peakForce_mN = 0.0;
};

// The recorder's side: drains the ring every few milliseconds, as the session store will.
void recordLoop(haptics::ServoLoop& loop, const std::atomic<bool>& running, Recording& rec) {
  std::vector<haptics::ServoSample> batch(4096);
  std::uint64_t next = 0;
  int building = 0;
  for (bool last = false; !last;) {
    last = !running.load(std::memory_order_acquire);
    std::size_t n;
    while ((n = loop.samples().pop(batch.data(), batch.size())) > 0) {
      for (std::size_t k = 0; k < n; ++k) {
        const haptics::ServoSample& s = batch[k];
        rec.gaps += s.tick - next;
        next = s.tick + 1;
        ++rec.samples;
        if (s.tool == haptics::ToolState::Building) {
          ++building;
        } else if (building > 0) {
          rec.handoverTicks.push_back(building);
          building = 0;
        }
        if ((s.toolEvents & (haptics::kGraspStarted | haptics::kContactStarted)) != 0) {
          ++rec.grasps;
        }
        if ((s.toolEvents & haptics::kGraspMissed) != 0) ++rec.missedGrasps;
        for (const auto& [bit, name] : core::kSafetyEventNames) {
          if ((s.safetyEvents & bit) != 0) ++rec.safety[name];
        }
        rec.peakForce_mN = std::max(
            rec.peakForce_mN, Eigen::Vector3d(s.force_mN[0], s.force_mN[1], s.force_mN[2]).norm());
      }
    }
    if (!last) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

int runServoCheck(const ServoCheckOptions& o) {
  const ResolvedOrgan organ = resolveOrgan(o.organ, o.source, 0.0);
  const core::TriangleMesh& mesh = organ.mesh.mesh;
  const haptics::Trajectory trajectory =
      o.script.empty() ? haptics::parseKeyframeScript(bench::cycleScript(mesh, o.seconds, o.tool),
                                                      "servo-check cycle")
                       : haptics::loadKeyframeScript(o.script);
  const haptics::DeviceInfo info =
      o.device == "touch" ? haptics::touchDevice() : haptics::phantomPremium15_6Dof();
  haptics::ScriptedDevice device(trajectory, info);
  const core::MeshBvh bvh(mesh);
  haptics::ToolSettings tools;
  tools.mode = o.tool;
  tools.buildBeside = !o.inlineBuild;
  organs::applyMaterial(organ.entry, tools.grasp, o.model);
  haptics::ServoSettings servo;
  // The device's workspace centred on the organ, as a trainer's set-up places it.
  servo.deviceOrigin_mm =
      0.5 * (mesh.positions().rowwise().minCoeff() + mesh.positions().rowwise().maxCoeff());
  haptics::ServoLoop loop(device, bvh, tools, servo);

  std::atomic<bool> running{true};
  Recording rec;
  std::thread recorder([&] { recordLoop(loop, running, rec); });
  // --render: the trainer's surface follower, on its own thread as a busy renderer.
  std::unique_ptr<core::SurfaceFollower> renderer;
  if (o.render) renderer = bench::startBusyRenderer(loop, mesh);

  const auto t0 = std::chrono::steady_clock::now();
  loop.start();
  std::this_thread::sleep_for(std::chrono::duration<double>(o.seconds));
  loop.stop();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  running.store(false, std::memory_order_release);
  recorder.join();
  std::uint64_t updates = 0;
  if (renderer != nullptr) {
    renderer->stop();
    updates = renderer->updates();
  }

  const haptics::ServoStats stats = loop.stats();
  const double rate = static_cast<double>(stats.ticks) / elapsed;
  std::vector<int> handover = rec.handoverTicks;
  std::sort(handover.begin(), handover.end());
  const int handoverMax = handover.empty() ? 0 : handover.back();
  const int handoverMedian = handover.empty() ? 0 : handover[handover.size() / 2];
  const bool lost = stats.ringOverflows > 0 || rec.gaps > 0;
  std::printf("servo-check: %s, %s, %.1f s, %s priority%s\n", organ.entry.name.c_str(),
              info.name.c_str(), elapsed,
              stats.realtimePriority ? "SCHED_FIFO real-time" : "normal (no real-time permission)",
              o.render ? ", busy render thread" : "");
  std::printf("  rate %.1f Hz over %llu ticks, %llu missed\n", rate,
              static_cast<unsigned long long>(stats.ticks),
              static_cast<unsigned long long>(stats.missedTicks));
  std::printf("  period [us]: p50 %.0f  p99 %.0f  p99.9 %.0f  max %.0f\n", stats.period.p50_us,
              stats.period.p99_us, stats.period.p999_us, stats.period.max_us);
  std::printf("  tick work [us]: p50 %.0f  p99 %.0f  max %.0f\n", stats.busy.p50_us,
              stats.busy.p99_us, stats.busy.max_us);
  std::printf(
      "  samples recorded %llu, ring overflows %llu; %llu grasps, handed over in %d ticks "
      "(median; max %d)\n",
      static_cast<unsigned long long>(rec.samples),
      static_cast<unsigned long long>(stats.ringOverflows),
      static_cast<unsigned long long>(rec.grasps), handoverMedian, handoverMax);
  if (o.render) {
    std::printf("  render: %llu surface updates\n", static_cast<unsigned long long>(updates));
  }
  if (!o.jsonPath.empty()) {
    writeJsonFile(o.jsonPath,
                  {{"organ", organ.entry.name},
                   {"device", info.name},
                   {"seconds", elapsed},
                   {"ticks", stats.ticks},
                   {"rate_hz", rate},
                   {"period_us", summaryJson(stats.period)},
                   {"tick_us", summaryJson(stats.busy)},
                   {"missed_ticks", stats.missedTicks},
                   {"ring_overflows", stats.ringOverflows},
                   {"samples_recorded", rec.samples},
                   {"samples_lost", rec.gaps},
                   {"realtime_priority", stats.realtimePriority},
                   {"lattice_build", o.inlineBuild ? "inline" : "beside"},
                   {"grasps", rec.grasps},
                   {"missed_grasps", rec.missedGrasps},
                   {"handover_ticks", {{"median", handoverMedian}, {"max", handoverMax}}},
                   {"peak_force_mN", rec.peakForce_mN},
                   {"safety_events", rec.safety},
                   {"render", {{"busy_thread", o.render}, {"surface_updates", updates}}}});
  }
  if (lost) std::fprintf(stderr, "palpa servo-check: samples were lost\n");
  return lost ? 1 : 0;
}

}  // namespace

Action addServoCheckCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "servo-check", "Run the 1 kHz servo loop on the scripted device and report its timing");
  auto o = std::make_shared<ServoCheckOptions>();
  cmd->add_option("--seconds", o->seconds, "how long to run")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 3600.0));
  addModelOption(cmd, o->model);
  cmd->add_option("--organ", o->organ, "an organ of the catalog or a mesh file")
      ->capture_default_str();
  addMeshSourceOptions(cmd, o->source);
  cmd->add_option("--script", o->script,
                  "JSON keyframes to play (default: grasp the organ's top, pull, twist and let "
                  "go every 3 s)");
  cmd->add_option("--device", o->device, "whose limits the safety applies")
      ->check(CLI::IsMember({"premium", "touch"}))
      ->capture_default_str();
  cmd->add_option("--tool", o->tool, "what the button does")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, haptics::ToolMode>{{"grasp", haptics::ToolMode::Grasp},
                                                   {"twist", haptics::ToolMode::Twist},
                                                   {"probe", haptics::ToolMode::Probe}},
          CLI::ignore_case))
      ->default_str("grasp");
  cmd->add_flag("--render", o->render,
                "also run a busy render thread that moves the surface as fast as it can");
  cmd->add_flag("--inline-build", o->inlineBuild,
                "build lattices inside the tick instead of beside the loop");
  cmd->add_option("--json", o->jsonPath, "write the figures as JSON");
  return [o] { return runServoCheck(*o); };
}

}  // namespace palpa::app
