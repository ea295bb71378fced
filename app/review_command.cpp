#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "organ_options.h"
#include "palpa/core/load_error.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/data/session_store.h"
#include "palpa/haptics/replay_capture.h"
#include "palpa/haptics/replay_device.h"
#include "palpa/ui/force_chart.h"
#include "palpa/ui/lattice_scene.h"
#include "palpa/ui/organ_view.h"
#include "palpa/ui/review_timeline.h"
#include "palpa/ui/review_window.h"
#include "palpa/ui/view_video.h"
#include "session_scene.h"
#include "session_view.h"
#include "source_options.h"
#include "view_options.h"

namespace palpa::app {
namespace {

using nlohmann::json;

struct ReviewOptions {
  std::string session;  // its id or uuid
  SourceOptions source;
  std::string snapshot;
  double at = std::numeric_limits<double>::quiet_NaN();
  std::string video;
  int fps = 30;
  ViewFlags view;
};

std::vector<double> sampleTimes(const std::vector<core::ServoSample>& samples) {
  std::vector<double> t;
  t.reserve(samples.size());
  for (const core::ServoSample& s : samples) t.push_back(s.time_s);
  return t;
}

double norm3(const double* v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// Replays the session and renders it: one snapshot, a video, or the review window.
int runReview(const ReviewOptions& o) {
  ui::ViewOptions options = viewOptions(o.view);
  const std::unique_ptr<data::SessionSource> store = openSource(o.source);
  const std::int64_t session = store->findSession(o.session);
  SessionScene scene = loadSessionScene(*store, session, "", MeshSourceOptions{});
  // A two-handed session's review follows its left hand.
  scene.samples = haptics::handSamples(scene.samples, 0);
  const core::TriangleMesh& mesh = scene.organ.mesh.mesh;
  const core::MeshBvh bvh(mesh);
  const data::Scenario* scenario = scene.scenario ? &*scene.scenario : nullptr;
  const haptics::ToolSettings tools = sessionTools(scenario, scene.organ.entry, false);
  const haptics::ServoSettings servo = sessionServo(mesh);
  const haptics::DeviceInfo device = sessionDevice(scene.info);
  ui::ReviewTimeline timeline(sampleTimes(scene.samples));
  ui::HudState hud;
  hud.scenario = scene.info.scenario;
  // The task's overlays as the trainee saw them.
  std::optional<TaskReplay> task;
  if (scenario != nullptr) {
    task.emplace(*scenario, mesh, tools.grasp.captureDistance_mm, scene.samples);
  }
  const TaskReplay* shownTask = task ? &*task : nullptr;
  // The crushes and tears, bruised from their tick on.
  ReplaySource source;
  source.mesh = &mesh;
  source.bvh = &bvh;
  source.tools = tools;
  source.servo = servo;
  source.device = device;
  source.samples = &scene.samples;
  const SessionBruises bruises = sessionBruises(source);
  const std::string label = "session " + std::to_string(session);

  if (haptics::handoverTicks(scene.samples).empty() &&
      json::parse(scene.info.parametersJson.empty() ? "{}" : scene.info.parametersJson)
          .value("realtime", false)) {
    std::printf(
        "%s was recorded live without its handover ticks: its replay builds each lattice on "
        "the tick the grasp began, where the live loop handed it over a tick or two later\n",
        label.c_str());
  }
  if (!o.snapshot.empty()) {
    if (!std::isfinite(o.at) || o.at < timeline.start() || o.at > timeline.end()) {
      std::fprintf(stderr, "palpa review: --at %g is outside %s, which runs %.3f s to %.3f s\n",
                   o.at, label.c_str(), timeline.start(), timeline.end());
      return 2;
    }
    timeline.seek(o.at);
    const std::uint64_t tick = timeline.index();
    const std::vector<std::uint64_t> ticks{tick};
    const std::vector<haptics::CapturedFrame> frames =
        haptics::captureReplay(bvh, tools, servo, scene.samples, device, ticks);
    OffscreenView out(options, mesh, o.view.lattice);
    showSupport(out.view, tools);
    if (task) task->attach(out.view);
    showFrame(out.view, out.scene, frames.front(), frames.front().sample, hud, shownTask, tick);
    out.view.setBruises(bruises.upTo(tick));
    out.view.saveImage(o.snapshot);
    std::printf("%s at %.3f s (sample %llu, %s): %s\n", label.c_str(), scene.samples[tick].time_s,
                static_cast<unsigned long long>(tick), ui::stereoModeName(out.view.stereo()),
                o.snapshot.c_str());
    if (!out.view.stereoNotice().empty()) std::printf("  %s\n", out.view.stereoNotice().c_str());
    return 0;
  }

  if (!o.video.empty()) {
    // A frame every 1/fps s of the session's own time.
    std::vector<std::uint64_t> ticks;
    for (int j = 0;; ++j) {
      const double t = timeline.start() + j / static_cast<double>(o.fps);
      if (t > timeline.end()) break;
      timeline.seek(t);
      ticks.push_back(timeline.index());
    }
    const std::vector<haptics::CapturedFrame> frames =
        haptics::captureReplay(bvh, tools, servo, scene.samples, device, ticks);
    OffscreenView out(options, mesh, o.view.lattice);
    showSupport(out.view, tools);
    if (task) task->attach(out.view);
    ui::ViewVideo video(out.view, o.video, o.fps);
    // One frame per step of session time, repeated where the samples have a gap.
    auto frame = frames.begin();
    for (const std::uint64_t tick : ticks) {
      while (frame + 1 != frames.end() && frame->tick < tick) ++frame;
      showFrame(out.view, out.scene, *frame, frame->sample, hud, shownTask, frame->tick);
      out.view.setBruises(bruises.upTo(frame->tick));
      video.addFrame();
    }
    video.finish();
    std::printf("%s: %d frames at %d fps (%.2f s, %s) in %s\n", label.c_str(), video.frames(),
                o.fps, video.frames() / static_cast<double>(o.fps),
                ui::stereoModeName(out.view.stereo()), o.video.c_str());
    return 0;
  }

  // The window: the lattice state of every 10th sample, the chart of every sample.
  const std::uint64_t stride = 10;
  std::vector<std::uint64_t> ticks;
  for (std::uint64_t k = 0; k < scene.samples.size(); k += stride) ticks.push_back(k);
  std::printf("%s: replaying %zu samples for the review...\n", label.c_str(), scene.samples.size());
  std::fflush(stdout);
  const std::vector<haptics::CapturedFrame> frames =
      haptics::captureReplay(bvh, tools, servo, scene.samples, device, ticks);
  options.chartShare = 0.28;
  options.title =
      "Palpa review: " + label + " (" + scene.info.trainee + ", " + scene.info.scenario + ")";
  ui::OrganView view(options);
  view.showLattice(o.view.lattice);
  ui::LatticeScene lattice(view, mesh);
  view.fitCamera();
  showSupport(view, tools);
  if (task) task->attach(view);
  ui::ForceChart chart;
  std::vector<double> rendered, simulated;
  for (const core::ServoSample& s : scene.samples) {
    rendered.push_back(1e-3 * norm3(s.force_mN));
    simulated.push_back(1e-3 * norm3(s.simForce_mN));
  }
  const std::vector<double> times = sampleTimes(scene.samples);
  chart.setSamples(times, rendered, simulated);
  if (scenario != nullptr) chart.setSafeForce(1e-3 * scenario->safeForce_mN);
  std::vector<ui::ChartEvent> events;
  for (const data::SessionEvent& e : store->events(session)) {
    events.push_back({1e-6 * static_cast<double>(e.t_us), e.kind});
  }
  chart.setEvents(events);
  hud.notice = ui::kReviewControls;
  std::printf("%s\n", ui::kReviewControls);
  if (!view.stereoNotice().empty()) std::printf("%s\n", view.stereoNotice().c_str());
  // The lattice of the newest captured tick at or before the timeline's sample; the tool, the
  // force and the HUD of that sample itself.
  ui::runReviewWindow(view, chart, timeline, [&](double) {
    const std::size_t k = std::min(frames.size() - 1, timeline.index() / stride);
    showFrame(view, lattice, frames[k], scene.samples[timeline.index()], hud, shownTask,
              timeline.index());
    view.setBruises(bruises.upTo(timeline.index()));
  });
  return 0;
}

}  // namespace

Action addReviewCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "review",
      "Watch a recorded session: the window with its timeline and force chart, or a "
      "snapshot or video offscreen");
  auto o = std::make_shared<ReviewOptions>();
  cmd->add_option("--session", o->session,
                  "the session's id or uuid (palpa sessions lists them; --json shows the uuids)")
      ->required();
  addSourceOptions(cmd, o->source);
  CLI::Option* snapshot =
      cmd->add_option("--snapshot", o->snapshot, "write the view at --at as a PNG, offscreen");
  CLI::Option* at = cmd->add_option("--at", o->at, "the session time of the snapshot [s]");
  snapshot->needs(at);
  at->needs(snapshot);
  cmd->add_option("--video", o->video, "write the replay as an Ogg Theora video (.ogv)")
      ->excludes(snapshot);
  cmd->add_option("--fps", o->fps, "video frames per second of session time")
      ->check(CLI::Range(1, 240));
  addViewOptions(cmd, o->view);
  return [o] { return runReview(*o); };
}

}  // namespace palpa::app
