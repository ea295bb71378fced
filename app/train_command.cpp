#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "json_file.h"
#include "organ_options.h"
#include "palpa/core/load_error.h"
#include "palpa/core/mesh_bvh.h"
#include "palpa/data/metrics.h"
#include "palpa/data/recorder.h"
#include "palpa/data/scenario.h"
#include "palpa/data/session_store.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/mouse_device.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"
#ifdef PALPA_HAVE_OPENHAPTICS
#include "palpa/haptics/openhaptics_device.h"
#endif
#include "palpa/ui/lattice_scene.h"
#include "palpa/ui/organ_view.h"
#include "palpa/ui/tool_cues.h"
#include "palpa/ui/trainer_window.h"
#include "session_finish.h"
#include "session_scene.h"
#include "session_view.h"
#include "task_view.h"
#include "view_options.h"

namespace palpa::app {
namespace {

using Clock = std::chrono::steady_clock;

// How long a message such as "too far: 11 mm" stays in the view [s].
constexpr double kMessage_s = 2.5;
// The task's progress at which it counts as done (the metric reaches 0.9999 on a full pull,
// its last sample a tick before the peak).
constexpr double kTaskDone = 0.99;

struct TrainOptions {
  std::string organ;
  MeshSourceOptions source;
  std::string device = "mouse";
  std::string script;
  std::string trainee;
  std::string scenario;
  std::string db;
  double seconds = 0.0;
  double fps = 60.0;
  double cardSeconds = 0.0;
  bool offscreen = false;
  std::string snapshot;
  std::string jsonPath;
  ViewFlags view;
};

std::atomic<bool> g_stop{false};

extern "C" void onTrainSignal(int) {
  g_stop.store(true);
}

// The window's pointer, onto the mouse stylus; with two (--device mouse,mouse), onto the
// active one, Tab switching hands, so that one hand can hold a retraction (space toggles its
// grasp) while the pointer works the other.
class MouseInput final : public ui::PointerInput {
 public:
  explicit MouseInput(std::vector<haptics::MouseDevice*> devices) : m_devices(std::move(devices)) {}
  void moveBy(const Eigen::Vector3d& delta_mm) override { active().moveBy(delta_mm); }
  void twistBy(const Eigen::Vector3d& axis, double angle_rad) override {
    active().twistBy(axis, angle_rad);
  }
  void setGrasp(bool pressed) override { active().setGrasp(pressed); }
  bool graspPressed() const override { return m_devices[m_active]->graspPressed(); }
  void switchHand() override {
    m_active = (m_active + 1) % m_devices.size();
    std::printf("palpa train: the pointer drives the %s hand\n", m_active == 0 ? "left" : "right");
  }

 private:
  haptics::MouseDevice& active() { return *m_devices[m_active]; }
  std::vector<haptics::MouseDevice*> m_devices;
  std::size_t m_active = 0;
};

double norm3(const double* v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

// A hand's tool and force arrow where its newest sample has them; with the tool free, its
// cues (distance, reach, shadow) from the organ at rest, which it returns.
ui::ToolCues showHand(ui::OrganView& view, const ui::ToolCueFinder& cueFinder,
                      const core::ServoSample& s, bool haveSample, int hand) {
  core::Pose tip;
  tip.position = Eigen::Vector3d(s.position_mm[0], s.position_mm[1], s.position_mm[2]);
  tip.orientation =
      Eigen::Quaterniond(s.orientation[0], s.orientation[1], s.orientation[2], s.orientation[3]);
  const bool free = s.tool == core::ToolState::Free || s.tool == core::ToolState::Relaxing;
  const ui::ToolCues cues = free ? cueFinder.find(tip.position) : ui::ToolCues{};
  view.setTool(tip, s.tool == core::ToolState::Grasping || s.tool == core::ToolState::Building,
               free && haveSample ? &cues : nullptr, hand);
  view.setForce(tip.position, Eigen::Vector3d(s.force_mN[0], s.force_mN[1], s.force_mN[2]), hand);
  return cues;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

int runTrain(const TrainOptions& o) {
  ui::ViewOptions options = viewOptions(o.view);
  options.offscreen = o.offscreen;
  options.title = "Palpa: " + o.organ;
  const bool record = !o.trainee.empty();
  if (record != !o.scenario.empty()) {
    std::fprintf(stderr, "palpa train: give --trainee and --scenario together to record\n");
    return 2;
  }
  if (o.offscreen && o.device != "script" && o.seconds <= 0.0) {
    std::fprintf(stderr, "palpa train: --offscreen has no window to quit: give --seconds\n");
    return 2;
  }
  if (!o.snapshot.empty()) {
    // Fails here rather than after the session, so that a bad path loses nothing.
    std::FILE* probe = std::fopen(o.snapshot.c_str(), "ab");
    if (probe == nullptr) throw LoadError(o.snapshot, 0, std::strerror(errno));
    std::fclose(probe);
  }
  ui::requireDisplay();
  std::optional<data::Scenario> scenario;
  if (!o.scenario.empty()) scenario = data::resolveScenario(o.scenario);
  // --organ, else the scenario's, else the built-in liver.
  const std::string organName =
      !o.organ.empty() ? o.organ : (scenario ? scenario->organ : std::string("liver"));
  const ResolvedOrgan organ = resolveOrgan(organName, o.source, 0.0);
  const core::TriangleMesh& mesh = organ.mesh.mesh;
  const core::MeshBvh bvh(mesh);

  // The devices, one per hand: the mouse, a PHANToM through OpenHaptics, or a keyframe script
  // (two hands with "mouse,mouse" or a two-handed script).
  std::vector<std::unique_ptr<haptics::Device>> devices;
  std::vector<haptics::MouseDevice*> mice;
  std::uint64_t scriptTicks = 0;
  const Eigen::Vector3d lo = mesh.positions().rowwise().minCoeff();
  const Eigen::Vector3d hi = mesh.positions().rowwise().maxCoeff();
  if (o.device == "mouse" || o.device == "mouse,mouse") {
    // Above the organ's centre; two hands a quarter of its width either side.
    const int hands = o.device == "mouse" ? 1 : 2;
    for (int h = 0; h < hands; ++h) {
      const double side = hands == 1 ? 0.0 : (h == 0 ? -0.25 : 0.25) * (hi.x() - lo.x());
      const Eigen::Vector3d start(0.5 * (lo.x() + hi.x()) + side, 0.5 * (lo.y() + hi.y()),
                                  hi.z() + 15.0);
      auto m = std::make_unique<haptics::MouseDevice>(start, mouseDeviceInfo(mesh));
      mice.push_back(m.get());
      devices.push_back(std::move(m));
    }
  } else if (o.device == "phantom" || o.device == "phantom,phantom") {
    const bool two = o.device == "phantom,phantom";
#ifdef PALPA_HAVE_OPENHAPTICS
    if (two) {
      // HD's scheduler is one per process and an OpenHapticsDevice owns it (its callback
      // makes its own device current), so two of them would each start it: both PHANToMs need
      // one callback that reads and sends both, which this build does not have yet.
      std::fprintf(stderr,
                   "palpa train: --device phantom,phantom needs both PHANToMs in one HD "
                   "scheduler callback, which this build does not have yet: use --device "
                   "phantom, or mouse,mouse for two hands\n");
      return 2;
    }
    devices.push_back(std::make_unique<haptics::OpenHapticsDevice>());
#else
    std::fprintf(stderr,
                 "palpa train: this build has no OpenHaptics (the HD SDK was not found when it "
                 "was built): use --device %s\n",
                 two ? "mouse,mouse" : "mouse");
    return 2;
#endif
  } else {
    std::string script = o.script;
    if (script.empty() && scenario) script = scenario->scriptPath;
    if (script.empty()) {
      std::fprintf(stderr, "palpa train: --device script needs --script FILE or a scenario\n");
      return 2;
    }
    devices = scriptedDevices(haptics::loadHandScripts(script), haptics::phantomPremium15_6Dof(),
                              scriptTicks);
  }
  haptics::Device* device = devices[0].get();
  const haptics::ToolSettings tools =
      sessionTools(scenario ? &*scenario : nullptr, organ.entry, true);
  const haptics::ServoSettings servo = sessionServo(mesh);
  std::unique_ptr<haptics::ServoLoop> loopOwner =
      devices.size() == 1 ? std::make_unique<haptics::ServoLoop>(*devices[0], bvh, tools, servo)
                          : std::make_unique<haptics::ServoLoop>(*devices[0], *devices[1], bvh,
                                                                 tools, tools, servo);
  haptics::ServoLoop& loop = *loopOwner;

  ui::OrganView view(options);
  view.showLattice(o.view.lattice);
  ui::LatticeScene scene(view, mesh);
  view.fitCamera();
  showSupport(view, tools);
  // Where the tool is against the organ, and the task drawn on it.
  const ui::ToolCueFinder cueFinder(mesh, tools.grasp.captureDistance_mm);
  std::optional<ui::TaskMarker> marker;
  if (scenario) {
    marker = taskMarker(*scenario, cueFinder);
    view.setTask(&*marker);
  }
  if (!view.stereoNotice().empty()) std::printf("palpa train: %s\n", view.stereoNotice().c_str());

  // Recording: the session store's recorder drains the loop's ring on its own thread.
  std::optional<data::SessionStore> store;
  std::unique_ptr<data::Recorder> recorder;
  std::int64_t session = 0;
  const std::string dbPath = o.db.empty() ? data::SessionStore::defaultPath() : o.db;
  if (record) {
    store.emplace(dbPath);
    data::SessionStart start;
    start.trainee = o.trainee;
    start.scenario = scenario->name;
    start.scenarioJson = data::scenarioJson(*scenario);
    start.organ = organ.entry.name;
    start.organJson = organs::organEntryJson(organ.entry).dump();
    start.device = o.device + ": " + device->info().name;
    start.appVersion = PALPA_VERSION;
    nlohmann::json parameters = sessionParameters(organName, o.source, device->info());
    parameters["input"] = o.device;
    parameters["realtime"] = true;
    start.parametersJson = parameters.dump();
    session = store->beginSession(start);
    recorder = std::make_unique<data::Recorder>(dbPath, session, loop.samples());
    recorder->start();
    std::printf("session %lld: %s on %s for %s\n", static_cast<long long>(session),
                scenario->name.c_str(), organ.entry.name.c_str(), o.trainee.c_str());
  }

  // The render side of the loop, once per frame on this thread.
  std::shared_ptr<const haptics::GraspModel> model;
  std::vector<core::ServoSample> history;  // a sample per frame, for the task's progress
  std::vector<ui::Bruise> bruises;         // one per record of the loop's damage log
  std::vector<double> frameTimes_s;
  const Clock::time_point began = Clock::now();
  Clock::time_point last = began, windowStart = began;
  std::uint64_t windowTicks = 0;
  int windowFrames = 0;
  double rate = std::numeric_limits<double>::quiet_NaN();
  double fps = std::numeric_limits<double>::quiet_NaN();
  double progress = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t lastTick = ~0ull;
  bool haveSample = false, haveRight = false;
  // The trainee's messages, and how the session ended.
  struct Shown {
    double time_s;
    std::string text;
  };
  std::vector<Shown> messages;
  std::string message;
  Clock::time_point messageUntil = began;
  bool wasPressed = false, grasped = false;
  double firstTime_s = std::numeric_limits<double>::quiet_NaN();
  std::string ending;
  const std::string instruction = scenario ? taskInstruction(*scenario) : std::string();
  auto frame = [&]() -> bool {
    core::TripleBuffer<core::LatticeSnapshot>& lattice = loop.lattice();
    lattice.take();
    const core::LatticeSnapshot& snapshot = lattice.front();
    if (snapshot.graspId != 0) {
      if (model == nullptr || model->id != snapshot.graspId) model = loop.latestModel();
      if (model != nullptr && model->id == snapshot.graspId) {
        scene.show(snapshot, model->lattice, model->marked);
      }
    } else {
      scene.showRest();
    }
    // The crushes and tears since the last frame, from the loop's damage log (every one, where
    // the newest sample shows a tick in ~16), bruised where the jaws held on the surface as
    // this frame shows it: a frame or so after the tick, so a bruise can land a little off
    // where the tissue moved fast.
    for (const std::size_t n = loop.damage().count(); bruises.size() < n;) {
      const haptics::DamageRecord& d = loop.damage()[bruises.size()];
      ui::Bruise bruise;
      bruise.at_mm =
          scene.restPoint(Eigen::Vector3d(d.contact_mm[0], d.contact_mm[1], d.contact_mm[2]));
      bruise.severity = d.severity;
      bruise.tear = d.tear;
      bruise.radius_mm = tools.grasp.jawRadius_mm;
      bruises.push_back(bruise);
    }
    view.setBruises(bruises);
    // Until the loop has published a sample, the buffer's slot is no sample at all.
    haveSample = loop.latestSample().take() || haveSample;
    const core::ServoSample& s = loop.latestSample().front();
    // The right hand, in a two-handed session: its tool and force arrow too.
    const bool twoHands = loop.handCount() > 1;
    if (twoHands) haveRight = loop.latestSample(1).take() || haveRight;
    const core::ServoSample& right = loop.latestSample(1).front();
    if (haveRight) showHand(view, cueFinder, right, true, 1);
    // A missed grasp's tick, where this thread sees every tick.
    std::optional<core::ServoSample> missed;
    if (!record) {
      // Nobody records: empty the ring so that it never counts an overflow.
      std::array<core::ServoSample, 64> drained;
      for (std::size_t n; (n = loop.samples().pop(drained.data(), drained.size())) > 0;) {
        for (std::size_t k = 0; k < n; ++k) {
          if ((drained[k].toolEvents & core::kGraspMissed) != 0) missed = drained[k];
        }
      }
    }
    const bool free = s.tool == core::ToolState::Free || s.tool == core::ToolState::Relaxing;
    const ui::ToolCues cues = showHand(view, cueFinder, s, haveSample, 0);
    const Clock::time_point now = Clock::now();
    // A grasp the button asked for but the tool did not take: the tip was too far. Seen in
    // the ring's samples when nobody records, else as the button's press in this frame's
    // sample (a click shorter than a frame is recorded, but shows no message).
    const bool pressed = haveSample && (s.buttons & 1u) != 0;
    if (record && pressed && !wasPressed && tools.mode == haptics::ToolMode::Grasp &&
        s.tool == core::ToolState::Free && std::isfinite(cues.distance_mm) && !cues.inReach) {
      missed = s;
    }
    if (missed) {
      const double distance_mm =
          cueFinder
              .find(Eigen::Vector3d(missed->position_mm[0], missed->position_mm[1],
                                    missed->position_mm[2]))
              .distance_mm;
      char text[96];
      std::snprintf(text, sizeof text,
                    "too far: %.0f mm\nbring the tip closer, until it turns green", distance_mm);
      message = text;
      messageUntil = now + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(kMessage_s));
      messages.push_back({missed->time_s, text});
    }
    wasPressed = pressed;
    if (inContact(s)) grasped = true;
    if (!message.empty() && (now >= messageUntil || !free)) message.clear();
    view.setMessage(message);
    if (scenario && haveSample && s.tick != lastTick) {
      // A sample a frame: the tick that started a grasp or a contact is seldom among them, so
      // its event is marked on the first sample that shows the tool in it.
      core::ServoSample kept = s;
      if (core::startsContact(history.empty() ? nullptr : &history.back(), s)) {
        kept.toolEvents |=
            s.tool == core::ToolState::Probing ? core::kContactStarted : core::kGraspStarted;
      }
      history.push_back(kept);
      lastTick = s.tick;
      // Every frame, so that the task's end is seen at any frame rate (one light pass).
      progress = data::taskProgressSoFar(history, scenario->task).back();
    }
    frameTimes_s.push_back(std::chrono::duration<double>(now - last).count());
    last = now;
    ++windowFrames;
    const double window_s = std::chrono::duration<double>(now - windowStart).count();
    if (window_s >= 0.5) {
      const std::uint64_t ticks = loop.tickCount();
      rate = static_cast<double>(ticks - windowTicks) / window_s;
      fps = windowFrames / window_s;
      windowTicks = ticks;
      windowFrames = 0;
      windowStart = now;
    }
    if (haveSample && !std::isfinite(firstTime_s)) firstTime_s = s.time_s;
    ui::HudState hud;
    hud.instruction = instruction;
    const double taskTime_s = haveSample ? s.time_s - firstTime_s : 0.0;
    if (scenario) {
      hud.timeLeft_s = scenario->timeLimit_s - taskTime_s;
      hud.safeForce_N = scenario->safeForce_mN / 1000.0;
      view.setTaskProgress(progress);
    }
    if (free && haveSample) {
      hud.distance_mm = cues.distance_mm;
      hud.inReach = cues.inReach;
    }
    hud.force_N = 1e-3 * norm3(s.force_mN);
    hud.tissueForce_N = 1e-3 * norm3(s.simForce_mN);
    hud.torque_Nmm = 1e-3 * norm3(s.torque_mNmm);
    hud.hapticRate_Hz = rate;
    hud.fps = fps;
    hud.time_s = s.time_s;
    hud.progress = progress;
    hud.scenario = scenario ? scenario->name : "";
    hud.tool = core::toolStateName(s.tool);
    if (haveRight) {
      hud.right.force_N = 1e-3 * norm3(right.force_mN);
      hud.right.tissueForce_N = 1e-3 * norm3(right.simForce_mN);
      hud.right.torque_Nmm = 1e-3 * norm3(right.torque_mNmm);
      hud.right.tool = core::toolStateName(right.tool);
    }
    if (!mice.empty()) hud.notice = ui::kTrainerControls;
    view.setHud(hud);
    const double elapsed = std::chrono::duration<double>(now - began).count();
    if (g_stop.load()) {
      ending = "interrupted";
      return false;
    }
    if (o.seconds > 0.0 && elapsed >= o.seconds) {
      ending = "time up";
      return false;
    }
    if (scriptTicks > 0 && loop.tickCount() >= scriptTicks) {
      ending = "the script ended";
      return false;
    }
    if (scenario && record) {
      // The task done and let go, or the time out (where the rubric's time item reaches 0).
      if (grasped && free && std::isfinite(progress) && progress >= kTaskDone) {
        ending = "task done";
        return false;
      }
      if (taskTime_s >= data::timeOut_s(*scenario)) {
        ending = "time out";
        return false;
      }
    }
    return true;
  };

  std::signal(SIGINT, onTrainSignal);
  std::signal(SIGTERM, onTrainSignal);
  loop.start();
  std::unique_ptr<MouseInput> input;
  if (!mice.empty()) input = std::make_unique<MouseInput>(mice);
  if (!o.offscreen) {
    if (input != nullptr) std::printf("%s\n", ui::kTrainerControls);
    ui::runTrainerWindow(view, input.get(), frame, o.fps);
  } else {
    // Offscreen: frames as fast as they render, or at --fps.
    const double period_s = o.fps > 0.0 ? 1.0 / o.fps : 0.0;
    Clock::time_point next = Clock::now();
    while (frame()) {
      view.render();
      if (period_s > 0.0) {
        next +=
            std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_s));
        std::this_thread::sleep_until(next);
      }
    }
  }
  loop.stop();
  const double wall_s = std::chrono::duration<double>(Clock::now() - began).count();
  const haptics::ServoStats stats = loop.stats();
  // The first frame's time includes the set-up; leave it out of the frame statistics.
  if (!frameTimes_s.empty()) frameTimes_s.erase(frameTimes_s.begin());
  const double medianFrame_s = median(frameTimes_s);
  std::printf(
      "%zu frames in %.2f s at %dx%d (%s): median frame %.2f ms = %.1f fps; haptic loop "
      "%.1f Hz over %llu ticks, p99 period %.0f us\n",
      frameTimes_s.size() + 1, wall_s, options.width, options.height,
      ui::stereoModeName(view.stereo()), 1e3 * medianFrame_s, 1.0 / medianFrame_s,
      stats.ticks / wall_s, static_cast<unsigned long long>(stats.ticks), stats.period.p99_us);
  int code = 0;
  // The score card stays until a key is pressed in a trainee's window; a scripted or timed
  // (--seconds) run's, or an interrupted one's, only when asked to (--card-seconds), and a
  // signal ends that wait too.
  const bool asked = o.cardSeconds > 0.0;
  const bool waitForKey = record && !o.offscreen && !g_stop.load() &&
                          (asked || (o.device != "script" && !(o.seconds > 0.0)));
  std::string card, endingShown;
  nlohmann::json result{{"organ", organ.entry.name},
                        {"device", o.device},
                        {"width", options.width},
                        {"height", options.height},
                        {"stereo", ui::stereoModeName(view.stereo())},
                        {"frames", frameTimes_s.size() + 1},
                        {"wall_s", wall_s},
                        {"median_frame_ms", 1e3 * medianFrame_s},
                        {"median_fps", 1.0 / medianFrame_s},
                        {"servo_ticks", stats.ticks},
                        {"haptic_rate_hz", stats.ticks / wall_s}};
  if (record) {
    recorder->stop();
    const data::RecorderStats rec = recorder->stats();
    const bool lost = rec.samplesPending > 0 || rec.samplesDropped > 0 || stats.ringOverflows > 0;
    std::vector<data::Metric> metrics;
    const data::Score score =
        finishSession(*store, session, *scenario, g_stop.load(), lost, metrics);
    std::printf("recorded session %lld into %s\n", static_cast<long long>(session), dbPath.c_str());
    printScore(score, metrics);
    result["session"] = session;
    result["score"] = score.total;
    if (ending.empty()) ending = "quit";
    result["ending"] = ending;
    endingShown = ending;
    card = scoreCardText(*scenario, score, waitForKey ? "press any key to close" : "");
    code = lost ? 1 : 0;
  }
  if (!o.snapshot.empty() || record) frame();
  if (record) {
    view.setMessage(endingShown);
    view.setScoreCard(card);
  }
  if (!o.snapshot.empty()) view.saveImage(o.snapshot);
  nlohmann::json shown = nlohmann::json::array();
  for (const Shown& m : messages) shown.push_back({{"time_s", m.time_s}, {"text", m.text}});
  result["messages"] = shown;
  // The tools the last frame drew, each hand's tip as its actors place it.
  nlohmann::json drawn = nlohmann::json::array();
  for (const Eigen::Vector3d& p : view.toolTips()) drawn.push_back({p.x(), p.y(), p.z()});
  result["tools_drawn"] = drawn;
  if (record) result["score_card"] = card;
  // Everything is written before the card waits: nothing depends on how it is closed.
  if (!o.jsonPath.empty()) writeJsonFile(o.jsonPath, result);
  std::fflush(stdout);
  if (waitForKey) ui::showUntilKey(view, o.cardSeconds, &g_stop);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return g_stop.load() ? 130 : code;
}

}  // namespace

Action addTrainCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "train", "Open the trainer window: grasp, pull and twist an organ, see it deform in stereo");
  auto o = std::make_shared<TrainOptions>();
  cmd->add_option("--organ", o->organ, "a built-in organ (palpa organs) or a mesh file")
      ->default_str("liver");
  addMeshSourceOptions(cmd, o->source);
  cmd->add_option("--device", o->device,
                  "mouse, phantom (OpenHaptics), or script (plays --script or the scenario's, "
                  "one- or two-handed); two hands: mouse,mouse (Tab switches the hand the "
                  "pointer drives) or phantom,phantom")
      ->check(CLI::IsMember({"mouse", "phantom", "script", "mouse,mouse", "phantom,phantom"}))
      ->default_str("mouse");
  cmd->add_option("--script", o->script, "JSON keyframes for --device script");
  cmd->add_option("--trainee", o->trainee, "record the session for this trainee");
  cmd->add_option("--scenario", o->scenario, "the scenario to record and score");
  cmd->add_option("--db", o->db, "the session database (default: the user's palpa.db)");
  cmd->add_option("--seconds", o->seconds, "close after this long (0: when the user quits)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--fps", o->fps, "frames per second to aim for (0: as fast as they render)")
      ->check(CLI::Range(0.0, 1000.0))
      ->default_str("60");
  cmd->add_option("--card-seconds", o->cardSeconds,
                  "how long the score card stays at the end (0: until a key; a scripted or "
                  "--seconds run does not wait unless given this)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--offscreen", o->offscreen, "render without a window on screen");
  cmd->add_option("--snapshot", o->snapshot, "write the last frame as a PNG");
  cmd->add_option("--json", o->jsonPath, "write the frame and loop rates as JSON");
  addViewOptions(cmd, o->view);
  return [o] { return runTrain(*o); };
}

}  // namespace palpa::app
