#include <unistd.h>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "json_file.h"
#include "organ_options.h"
#include "palpa/centre/centre_source.h"
#include "palpa/centre/scoring_queue.h"
#include "palpa/core/load_error.h"
#include "palpa/data/metrics.h"
#include "palpa/data/recorder.h"
#include "palpa/data/scenario.h"
#include "palpa/data/session_store.h"
#include "palpa/haptics/keyframe_script.h"
#include "palpa/haptics/replay_device.h"
#include "palpa/haptics/scripted_device.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/haptics/trajectory.h"
#include "session_finish.h"
#include "session_scene.h"
#include "session_view.h"
#include "source_options.h"
#include "view_options.h"

namespace palpa::app {
namespace {

using nlohmann::json;

struct ScoreOptions {
  std::string scenario;
  std::string trainee;
  std::string script;
  std::string trajectory;
  std::int64_t replay = 0;
  std::string organ;
  MeshSourceOptions source;
  std::string db;
  std::string server;   // --all: the centre's sessions instead
  bool worker = false;  // --all --server: claim the unscored ones, beside other workers
  double lease_s = 60.0;
  double idle_s = 0.0;  // --worker: how long to wait for new sessions once none is left
  bool realtime = false;
  bool rough = false;  // play the scenario's rough script instead of its careful one
  bool all = false;
  int jobs = 2;
  std::string jsonPath;
  bool quiet = false;
  std::string images;
  ViewFlags view;
};

std::atomic<bool> g_interrupted{false};

extern "C" void onSignal(int) {
  g_interrupted.store(true);
}

// Runs the scripted or replayed stylus through the servo loop, recording every tick, then
// scores the session from what was recorded.
int runScore(const ScoreOptions& o) {
  const std::string dbPath = o.db.empty() ? data::SessionStore::defaultPath() : o.db;
  if (!o.images.empty()) {
    // A bad --size or --stereo, an unwritable folder or no display fail before the run.
    viewOptions(o.view);
    makeKeyFrameFolder(o.images);
    ui::requireDisplay();
  }
  data::SessionStore store(dbPath);
  if (store.interruptedAtOpen() > 0 && !o.quiet) {
    std::printf("%d session(s) left running by a process that died are now marked interrupted\n",
                store.interruptedAtOpen());
  }
  if (store.spilledSamplesMergedAtOpen() > 0 && !o.quiet) {
    std::printf("%llu spilled sample(s) of an earlier recording merged into its session\n",
                static_cast<unsigned long long>(store.spilledSamplesMergedAtOpen()));
  }
  if (!store.spillErrorAtOpen().empty()) {
    std::fprintf(stderr, "palpa score: a spill file is left unmerged: %s\n",
                 store.spillErrorAtOpen().c_str());
  }
  // What to replay, and the scenario and organ it ran with.
  std::optional<SessionScene> replayed;
  if (o.replay > 0) replayed = loadSessionScene(store, o.replay, o.organ, o.source);
  data::Scenario scenario;
  if (!o.scenario.empty()) {
    scenario = data::resolveScenario(o.scenario);
  } else if (replayed && replayed->scenario) {
    scenario = *replayed->scenario;
  } else {
    std::fprintf(stderr, "palpa score: give --scenario NAME|FILE\n");
    return 2;
  }
  std::string organName = replayed ? replayed->organName : o.organ;
  if (organName.empty()) organName = scenario.organ;
  ResolvedOrgan organ = replayed ? replayed->organ : resolveOrgan(organName, o.source, 0.0);

  // One device per hand: a two-handed script or session has a right hand as well.
  std::vector<std::unique_ptr<haptics::Device>> devices;
  std::uint64_t ticks = 0;
  std::string input;
  // A replay renders through the recorded device's limits, as the session did.
  const haptics::DeviceInfo info =
      replayed ? sessionDevice(replayed->info) : haptics::phantomPremium15_6Dof();
  // Live pacing builds lattices beside the loop; as fast as possible, inline and reproducible.
  const haptics::ToolSettings tools = sessionTools(&scenario, organ.entry, o.realtime);
  // Each hand's tools: a replay's with its jaws as recorded and its recorded handovers.
  std::vector<haptics::ToolSettings> handTools{tools};
  if (replayed) {
    const int hands = haptics::handCount(replayed->samples);
    handTools.clear();
    for (int h = 0; h < hands; ++h) {
      std::vector<core::ServoSample> own = haptics::handSamples(replayed->samples, h);
      ticks = std::max<std::uint64_t>(ticks, own.size());
      haptics::ToolSettings& hand = handTools.emplace_back(haptics::replayTools(tools, own));
      hand.handoverTicks = haptics::handoverTicks(own);
      devices.push_back(std::make_unique<haptics::ReplayDevice>(std::move(own), info));
    }
    input = "replay of session " + std::to_string(o.replay);
  } else {
    std::string script = o.script;
    if (o.trajectory.empty() && script.empty()) {
      script = o.rough ? scenario.roughScriptPath : scenario.scriptPath;
    }
    if (o.trajectory.empty() && script.empty()) {
      std::fprintf(stderr,
                   "palpa score: scenario %s has no %sscript: give --script, --trajectory "
                   "or --replay\n",
                   scenario.name.c_str(), o.rough ? "rough " : "");
      return 2;
    }
    haptics::HandScripts hands =
        o.trajectory.empty()
            ? haptics::loadHandScripts(script)
            : haptics::HandScripts{haptics::Trajectory::load(o.trajectory), std::nullopt};
    devices = scriptedDevices(std::move(hands), info, ticks);
    input = o.trajectory.empty() ? script : o.trajectory;
  }

  const core::TriangleMesh& mesh = organ.mesh.mesh;
  const core::MeshBvh bvh(mesh);
  // A replay hands each build over on the tick the recorded session did, live or not.
  if (handTools.size() < devices.size()) handTools.resize(devices.size(), tools);
  const haptics::ServoSettings servo = sessionServo(mesh);
  std::unique_ptr<haptics::ServoLoop> loopOwner;
  if (devices.size() == 1) {
    loopOwner = std::make_unique<haptics::ServoLoop>(*devices[0], bvh, handTools[0], servo);
  } else {
    loopOwner = std::make_unique<haptics::ServoLoop>(*devices[0], *devices[1], bvh, handTools[0],
                                                     handTools[1], servo);
  }
  haptics::ServoLoop& loop = *loopOwner;

  data::SessionStart start;
  start.trainee = o.trainee;
  start.scenario = scenario.name;
  start.scenarioJson = data::scenarioJson(scenario);
  start.organ = organ.entry.name;
  start.organJson = organs::organEntryJson(organ.entry).dump();
  start.device = (devices.size() > 1 ? "scripted, two hands: " : "scripted: ") + info.name;
  start.appVersion = PALPA_VERSION;
  json parameters = sessionParameters(organName, replayed ? replayed->source : o.source, info);
  parameters["input"] = input;
  parameters["realtime"] = o.realtime;
  parameters["replay_of"] = o.replay;
  start.parametersJson = parameters.dump();
  const std::int64_t session = store.beginSession(start);
  data::Recorder recorder(dbPath, session, loop.samples());
  if (!o.quiet) {
    std::printf("session %lld: %s on %s for %s (%s, %s)\n", static_cast<long long>(session),
                scenario.name.c_str(), organ.entry.name.c_str(), o.trainee.c_str(), input.c_str(),
                o.realtime ? "real time" : "as fast as it runs");
    std::fflush(stdout);
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  if (o.realtime) {
    recorder.start();
    loop.start();
    while (loop.tickCount() < ticks && !g_interrupted.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    loop.stop();
    recorder.stop();
  } else {
    // One thread: the ring is drained whenever it is half full, so no sample is dropped.
    const std::size_t half = loop.samples().capacity() / 2;
    for (std::uint64_t k = 0; k < ticks && !g_interrupted.load(); ++k) {
      loop.tick();
      if (loop.samples().size() >= half) recorder.flush();
    }
    recorder.stop();  // the last flush; what the database still refuses goes to the spill
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const data::RecorderStats rec = recorder.stats();
  const haptics::ServoStats stats = loop.stats();
  if (rec.errors > 0) {
    std::fprintf(stderr,
                 "palpa score: %llu recording error(s), last: %s; %llu sample(s) not "
                 "written (%llu of them in a spill file beside the database, merged at its "
                 "next open), %llu dropped\n",
                 static_cast<unsigned long long>(rec.errors), rec.lastError.c_str(),
                 static_cast<unsigned long long>(rec.samplesPending),
                 static_cast<unsigned long long>(rec.samplesSpilled),
                 static_cast<unsigned long long>(rec.samplesDropped));
  }
  if (!rec.spillError.empty()) {
    std::fprintf(stderr, "palpa score: the spill file failed too: %s\n", rec.spillError.c_str());
  }
  const bool interrupted = g_interrupted.load();
  const bool lost = rec.samplesPending > 0 || rec.samplesDropped > 0 || stats.ringOverflows > 0;
  std::vector<data::Metric> metrics;
  const data::Score score = finishSession(store, session, scenario, interrupted, lost, metrics);
  const std::vector<core::ServoSample> samples = store.samples(session);
  if (!o.quiet) {
    std::printf("recorded %zu samples (%llu ticks, %llu ring overflows) into %s\n", samples.size(),
                static_cast<unsigned long long>(stats.ticks),
                static_cast<unsigned long long>(stats.ringOverflows), dbPath.c_str());
    printScore(score, metrics);
  }
  // Key frames, from a replay of what was recorded: each build handed over on its recorded
  // tick, so the same as the run, with --realtime too.
  std::vector<std::string> keyFrames;
  // A two-handed session's key frames follow its left hand.
  const std::vector<core::ServoSample> leftSamples = haptics::handSamples(samples, 0);
  if (!o.images.empty() && !samples.empty()) {
    ReplaySource source;
    source.mesh = &mesh;
    source.bvh = &bvh;
    source.tools = tools;
    source.servo = servo;
    source.device = info;
    source.samples = &leftSamples;
    source.scenario = scenario.name;
    source.task = &scenario;
    ui::ViewOptions view = viewOptions(o.view);
    keyFrames = writeKeyFrames(source, o.images, view, o.view.lattice);
    if (!o.quiet) {
      std::printf("key frames:\n");
      for (const std::string& path : keyFrames) std::printf("  %s\n", path.c_str());
    }
  }
  if (!o.jsonPath.empty()) {
    json m = json::object();
    for (const data::Metric& x : metrics) m[x.name] = {{"value", x.value}, {"unit", x.unit}};
    writeJsonFile(o.jsonPath, {{"session", session},
                               {"db", dbPath},
                               {"scenario", scenario.name},
                               {"organ", organ.entry.name},
                               {"trainee", o.trainee},
                               {"samples", samples.size()},
                               {"ticks", stats.ticks},
                               {"ring_overflows", stats.ringOverflows},
                               {"recording_errors", rec.errors},
                               {"score", json::parse(data::scoreJson(score))},
                               {"key_frames", keyFrames},
                               {"metrics", m}});
  }
  if (interrupted) return 130;
  return lost ? 1 : 0;
}

// Rescores every session that has samples, from its recorded scenario, on `jobs` threads,
// each with its own connection.
int runScoreAll(const ScoreOptions& o) {
  const SourceOptions from{o.db, o.server};
  std::vector<data::SessionInfo> sessions;
  std::string where;
  {
    const std::unique_ptr<data::SessionSource> store = openSource(from);
    where = store->where();
    for (const data::SessionInfo& s : store->sessions()) {
      if (s.status != "running" && s.samples > 0) sessions.push_back(s);
    }
  }
  std::atomic<std::size_t> next{0}, done{0}, failed{0};
  std::mutex printMutex;
  auto progress = [&] {
    const std::size_t n = done.load(), total = sessions.size();
    const int width = 30;
    const int filled = total == 0 ? width : static_cast<int>(width * n / total);
    std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), n, total);
  };
  auto worker = [&] {
    const std::unique_ptr<data::SessionSource> store = openSource(from);
    for (std::size_t k; (k = next.fetch_add(1)) < sessions.size();) {
      const data::SessionInfo& s = sessions[k];
      try {
        const data::Scenario scenario =
            data::parseScenario(s.scenarioJson, "session " + std::to_string(s.id));
        const std::vector<core::ServoSample> samples = store->samples(s.id);
        std::vector<data::Metric> metrics = data::computeMetrics(samples, scenario);
        const data::Score score = data::scoreSession(metrics, scenario);
        data::addHandScores(metrics, scenario);
        store->writeScore(s.id, metrics, score.total, data::scoreJson(score));
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(printMutex);
        std::fprintf(stderr, "\nsession %lld: %s\n", static_cast<long long>(s.id), e.what());
        ++failed;
      }
      ++done;
      const std::lock_guard<std::mutex> lock(printMutex);
      progress();
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, o.jobs); ++j) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  progress();
  std::fprintf(stderr, "\n");
  std::printf("rescored %zu session(s) in %s", sessions.size() - failed.load(), where.c_str());
  if (failed.load() > 0) std::printf(", %zu failed", failed.load());
  std::printf("\n");
  return failed.load() > 0 ? 1 : 0;
}

// A scoring worker on the centre: claims the unscored sessions one at a time (beside other
// workers, on other machines too), scores each from its recorded scenario and writes the score
// only while its claim holds; `jobs` threads, each its own worker. Ends when none is left.
int runScoreWorker(const ScoreOptions& o) {
  char host[256] = "station";
  gethostname(host, sizeof host - 1);
  const std::string me = std::string(host) + ":" + std::to_string(getpid());
  std::size_t total = 0;
  std::string where;
  {
    const centre::CentreSource centre(o.server);
    where = centre.where();
    for (const data::SessionInfo& s : centre.sessions()) {
      if (!s.score && (s.status == "completed" || s.status == "interrupted")) ++total;
    }
  }
  std::atomic<std::size_t> done{0}, failed{0}, lost{0};
  std::mutex printMutex;
  auto progress = [&] {
    const std::size_t n = done.load();
    const int width = 30;
    const int filled = total == 0 ? width : static_cast<int>(width * std::min(n, total) / total);
    std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(filled, '#').c_str(),
                 std::string(width - filled, ' ').c_str(), n, total);
  };
  auto worker = [&](int j) {
    centre::ScoringQueue queue(o.server, me + "/" + std::to_string(j), o.lease_s);
    const centre::CentreSource centre(o.server);
    // With nothing to claim, look again every 0.2 s until idle_s has passed without work.
    auto next = [&]() -> std::optional<centre::Claim> {
      const auto giveUp =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(o.idle_s);
      for (;;) {
        std::optional<centre::Claim> claim = queue.claimNext();
        if (claim || std::chrono::steady_clock::now() >= giveUp) return claim;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    };
    while (const std::optional<centre::Claim> claim = next()) {
      try {
        const data::SessionInfo s = centre.session(claim->id);
        const data::Scenario scenario =
            data::parseScenario(s.scenarioJson, "session " + std::to_string(s.id));
        const std::vector<core::ServoSample> samples = centre.samples(s.id);
        std::vector<data::Metric> metrics = data::computeMetrics(samples, scenario);
        const data::Score score = data::scoreSession(metrics, scenario);
        data::addHandScores(metrics, scenario);
        if (!queue.finish(claim->uuid, score.total, data::scoreJson(score), metrics)) ++lost;
      } catch (const std::exception& e) {
        // Given back, to be tried again in a minute (by any worker), not at once by this one.
        queue.release(claim->uuid, 60.0);
        const std::lock_guard<std::mutex> lock(printMutex);
        std::fprintf(stderr, "\nsession %lld: %s\n", static_cast<long long>(claim->id), e.what());
        ++failed;
      }
      ++done;
      const std::lock_guard<std::mutex> lock(printMutex);
      progress();
    }
  };
  std::vector<std::thread> threads;
  std::vector<std::string> errors(static_cast<std::size_t>(std::max(1, o.jobs)));
  for (int j = 0; j < std::max(1, o.jobs); ++j) {
    threads.emplace_back([&, j] {
      try {
        worker(j);
      } catch (const std::exception& e) {
        errors[static_cast<std::size_t>(j)] = e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  progress();
  std::fprintf(stderr, "\n");
  for (const std::string& e : errors) {
    if (!e.empty()) throw LoadError(where, 0, "scoring worker: " + e);
  }
  std::printf("scored %zu session(s) on %s as worker %s", done.load() - failed.load() - lost.load(),
              where.c_str(), me.c_str());
  if (lost.load() > 0) std::printf(", %zu taken over by another worker", lost.load());
  if (failed.load() > 0) std::printf(", %zu failed", failed.load());
  std::printf("\n");
  return failed.load() > 0 ? 1 : 0;
}

}  // namespace

Action addScoreCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "score", "Run a scenario offscreen with a scripted or replayed stylus, record and score it");
  auto o = std::make_shared<ScoreOptions>();
  CLI::Option* all =
      cmd->add_flag("--all", o->all, "rescore every recorded session from its own scenario");
  cmd->add_option("--scenario", o->scenario, "a scenario of data/scenarios, or a file")
      ->excludes(all);
  cmd->add_option("--trainee", o->trainee, "who the session is recorded for")->excludes(all);
  CLI::Option* script = cmd->add_option("--script", o->script, "JSON keyframes to play");
  CLI::Option* rough =
      cmd->add_flag("--rough", o->rough,
                    "play the scenario's rough script (fast, overshooting, over the safe force) "
                    "instead of its careful one")
          ->excludes(script);
  CLI::Option* csv = cmd->add_option("--trajectory", o->trajectory, "CSV trajectory to play")
                         ->excludes(script)
                         ->excludes(rough);
  // A replay runs offline: it builds inline and hands each lattice over on its recorded tick,
  // which at live pacing would put the build on the servo thread.
  CLI::Option* replay =
      cmd->add_option("--replay", o->replay, "replay a recorded session's stylus (its id)")
          ->excludes(script)
          ->excludes(rough)
          ->excludes(csv)
          ->check(CLI::PositiveNumber);
  cmd->add_option("--organ", o->organ, "override the scenario's organ (a name or a mesh file)");
  addMeshSourceOptions(cmd, o->source);
  CLI::Option* db =
      cmd->add_option("--db", o->db, "the session database (default: the user's palpa.db)");
  cmd->add_option("--server", o->server,
                  "with --all: the centre server's sessions (libpq URL; default: $PALPA_SERVER "
                  "when no --db is given)")
      ->needs(all)
      ->excludes(db);
  CLI::Option* worker = cmd->add_flag("--worker", o->worker,
                                      "with --all --server: claim and score the unscored sessions, "
                                      "beside other workers on any machine");
  worker->needs(all);
  cmd->add_option("--lease", o->lease_s,
                  "a worker's claim on a session lasts this long unless finished [s]; a killed "
                  "worker's session goes to another after it")
      ->needs(worker)
      ->check(CLI::PositiveNumber);
  cmd->add_option("--idle", o->idle_s,
                  "a worker with nothing to claim waits this long for new sessions before it "
                  "ends [s] (default 0: ends at once)")
      ->needs(worker)
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--realtime", o->realtime,
                "pace the device at wall-clock 1 kHz through the servo thread, as a live session")
      ->excludes(replay);
  cmd->add_option("--jobs", o->jobs, "threads for --all")->check(CLI::Range(1, 64));
  cmd->add_option("--json", o->jsonPath, "write the score and metrics as JSON");
  cmd->add_flag("--quiet", o->quiet, "print nothing but errors");
  cmd->add_option("--images", o->images,
                  "write key frames (rest, pulled, twisted, peak force, slip, bruise, end) as PNGs "
                  "into DIR")
      ->excludes(all);
  addViewOptions(cmd, o->view);
  return [o] {
    if (o->all) {
      ScoreOptions resolved = *o;
      resolved.server = serverOf({o->db, o->server});
      if (resolved.worker) {
        if (resolved.server.empty()) {
          throw std::invalid_argument("score --worker: give --server URL or set PALPA_SERVER");
        }
        return runScoreWorker(resolved);
      }
      return runScoreAll(resolved);
    }
    if (o->trainee.empty()) {
      std::fprintf(stderr, "palpa score: give --trainee NAME (or --all)\n");
      return 2;
    }
    return runScore(*o);
  };
}

}  // namespace palpa::app
