// palpa train, palpa review and palpa score --images end to end, on the tests' X display.
#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "palpa_process.h"
#include "postgres_server.h"

namespace palpa::test {
namespace {

struct Png {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  // rows bottom up
  int at(int x, int y, int c) const { return rgb[3 * (y * width + x) + c]; }
};

Png readPng(const std::string& path) {
  vtkNew<vtkPNGReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* image = reader->GetOutput();
  int dims[3];
  image->GetDimensions(dims);
  Png png;
  png.width = dims[0];
  png.height = dims[1];
  const int n = image->GetNumberOfScalarComponents();
  const auto* p = static_cast<const unsigned char*>(image->GetScalarPointer());
  if (p == nullptr) return png;
  for (int i = 0; i < png.width * png.height; ++i) {
    for (int c = 0; c < 3; ++c) png.rgb.push_back(p[n * i + c]);
  }
  return png;
}

int fleshPixels(const Png& png) {
  int n = 0;
  for (int i = 0; i < png.width * png.height; ++i) {
    if (png.rgb[3 * i] > png.rgb[3 * i + 1] + 40) ++n;
  }
  return n;
}

class ViewCommands : public CommandTest {
 protected:
  // A sphere_retract session (grasp at 0.2 s, a 20 mm pull over 1 s) in this test's database.
  std::string recordSphere() {
    const Result r =
        run("score --scenario sphere_retract --trainee viewer --quiet --db " + path("s.db"));
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return path("s.db");
  }
};

TEST_F(ViewCommands, TrainWindowRendersAScriptedGraspAndRecordsIt) {
  const Result r =
      run("train --device script --scenario sphere_retract --trainee t --size "
          "320x256 --fps 0 --snapshot " +
          path("w.png") + " --json " + path("w.json") + " --db " + path("t.db"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const nlohmann::json j = readJson(path("w.json"));
  EXPECT_EQ(j["organ"], "sphere");
  EXPECT_GT(j["frames"].get<int>(), 5);
  EXPECT_GT(j["median_fps"].get<double>(), 0.0);
  // The script ran at 1 kHz on the servo thread until the task was done and let go, some
  // 3 s into its 3.5 s.
  EXPECT_GE(j["servo_ticks"].get<int>(), 2000);
  EXPECT_EQ(j["session"].get<int>(), 1);
  EXPECT_NE(r.output.find("score"), std::string::npos);
  // The session ends on the score card: every rubric item with its points and reason.
  const std::string card = j["score_card"].get<std::string>();
  for (const char* item : {"completion", "force", "time", "economy", "smoothness", "tissue"}) {
    EXPECT_NE(card.find(item), std::string::npos) << item << " in\n" << card;
  }
  EXPECT_NE(card.find("retracted "), std::string::npos) << card;
  EXPECT_NE(card.find(" of 20 mm"), std::string::npos) << card;
  char total[32];
  std::snprintf(total, sizeof total, "score %.1f / 100", j["score"].get<double>());
  EXPECT_NE(card.find(total), std::string::npos) << card;
  // A completed task ends the session when let go. In a sanitizer build the grasp's build is
  // slow enough that the script's pull starts late and falls short of the task (96%), and
  // the script's end ends the session instead.
  if (card.find("the task 100% done") != std::string::npos) {
    EXPECT_EQ(j["ending"], "task done");
  } else {
    EXPECT_EQ(j["ending"], "the script ended") << card;
  }
  const Png png = readPng(path("w.png"));
  EXPECT_EQ(png.width, 320);
  EXPECT_EQ(png.height, 256);
  // The organ around the card, and the card's dark panel over its middle.
  EXPECT_GT(fleshPixels(png), 320 * 256 / 40);
  EXPECT_LT(png.at(160, 128, 0), 90);
  // The recorded session reviews like any other.
  const Result review = run("review --session 1 --snapshot " + path("r.png") +
                            " --at 0.5 --size 160x128 --db " + path("t.db"));
  EXPECT_EQ(review.exitCode, 0) << review.output;
}

// A two-handed script draws both hands' tools where the script left them: the left grasps the
// sphere's top left of centre and lifts it, the right grasps right of centre and pulls out.
TEST_F(ViewCommands, TrainDrawsBothHandsOfATwoHandedScript) {
  const std::string script = write("two.json", R"({
    "left": {"start": {"position_mm": [-15, 0, 65]}, "steps": [
      {"grasp_at_mm": [-15, 0, 43], "approach_s": 0.3}, {"move_mm": [0, 0, 8], "over_s": 0.5},
      {"hold_s": 0.3}]},
    "right": {"start": {"position_mm": [15, 0, 65]}, "steps": [{"hold_s": 0.2},
      {"grasp_at_mm": [15, 0, 43], "approach_s": 0.3}, {"move_mm": [4, 0, 4], "over_s": 0.5},
      {"hold_s": 0.1}]}})");
  const Result r = run("train --device script --organ sphere --script " + script +
                       " --offscreen --size 320x256 --fps 0 --snapshot " + path("two.png") +
                       " --json " + path("two.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const nlohmann::json j = readJson(path("two.json"));
  const nlohmann::json& drawn = j["tools_drawn"];
  ASSERT_EQ(drawn.size(), 2u) << j.dump();
  const double expected[2][3] = {{-15, 0, 51}, {19, 0, 47}};
  for (int hand = 0; hand < 2; ++hand) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(drawn[hand][c].get<double>(), expected[hand][c], 1e-6) << hand << " " << c;
    }
  }
  const Png png = readPng(path("two.png"));
  EXPECT_EQ(png.width, 320);
  // The right hand's brass shaft shows: green 0.81 and blue 0.44 of red, where the flesh's
  // green is under 0.7 of its red even in a highlight, the left's steel has blue above red and
  // the grasping tips' orange has blue under 0.3 of red.
  int brass = 0;
  for (int i = 0; i < png.width * png.height; ++i) {
    const double red = png.rgb[3 * i], green = png.rgb[3 * i + 1], blue = png.rgb[3 * i + 2];
    if (red > 100 && green > 0.72 * red && green < 0.87 * red && blue > 0.3 * red &&
        blue < 0.55 * red) {
      ++brass;
    }
  }
  EXPECT_GT(brass, 20);
}

TEST_F(ViewCommands, AMissedGraspShowsHowFarTheTipWas) {
  // The tip comes down over the sphere's top (r 45) but stops 13 mm short, and grasps there;
  // then, beside it, a run that only hovers there.
  auto script = [&](const std::string& name, bool grasp) {
    std::ofstream out(path(name));
    out << R"({"start": {"position_mm": [0, 0, 75]}, "steps": [)"
        << (grasp ? R"({"grasp_at_mm": [0, 0, 58], "approach_s": 0.5}, {"hold_s": 0.3},
                       {"release": true}, {"hold_s": 0.7}]})"
                  : R"({"move_mm": [0, 0, -17], "over_s": 0.5}, {"hold_s": 1.0}]})");
  };
  script("miss.json", true);
  script("hover.json", false);
  for (const char* run_ : {"miss", "hover"}) {
    const std::string name(run_);
    const Result r = run("train --device script --organ sphere --script " + path(name + ".json") +
                         " --size 400x320 --fps 0 --snapshot " + path(name + ".png") + " --json " +
                         path(name + ".out"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  const nlohmann::json miss = readJson(path("miss.out"));
  ASSERT_EQ(miss["messages"].size(), 1u) << miss.dump();
  EXPECT_EQ(miss["messages"][0]["text"].get<std::string>().rfind("too far: 13 mm", 0), 0u)
      << miss.dump();
  EXPECT_EQ(readJson(path("hover.out"))["messages"].size(), 0u);
  // The message is in the view, in yellow below the organ's middle, and only after the miss.
  auto yellowText = [](const Png& png) {
    int n = 0;
    for (int y = png.height / 10; y < png.height * 3 / 10; ++y) {
      for (int x = png.width / 4; x < png.width * 3 / 4; ++x) {
        n += png.at(x, y, 0) > 200 && png.at(x, y, 1) > 150 && png.at(x, y, 2) < 120;
      }
    }
    return n;
  };
  EXPECT_GT(yellowText(readPng(path("miss.png"))), 100);
  EXPECT_EQ(yellowText(readPng(path("hover.png"))), 0);
}

TEST_F(ViewCommands, SnapshotsAtRestAndMidPullDifferMostWhereThePullIs) {
  const std::string db = recordSphere();
  for (const char* at : {"0", "1.5"}) {
    const Result r = run("review --session 1 --size 400x320 --db " + db + " --snapshot " +
                         path(std::string("at") + at + ".png") + " --at " + at);
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  const Png rest = readPng(path("at0.png"));
  const Png pulled = readPng(path("at1.5.png"));
  ASSERT_EQ(rest.rgb.size(), pulled.rgb.size());
  ASSERT_EQ(rest.width, 400);
  // The sphere is grasped on top and pulled up 10 mm (halfway through the careful script's
  // eased 20 mm); the tool comes down to it from above.
  // The whole sphere follows (the tissue model's lattice holds all of it, glued below
  // z = -40), so its shading shifts everywhere a little; strong changes are at the pull, and
  // the glued base does not move. Only pixels that are the organ in both frames count: its
  // outline shifts a pixel against the tray, and the HUD's and the force bar's text changes.
  auto flesh = [](const Png& p, int x, int y) { return p.at(x, y, 0) > p.at(x, y, 1) + 40; };
  int changed = 0, strongAbove = 0, strongBelow = 0, changedBase = 0;
  for (int y = 0; y < rest.height; ++y) {
    for (int x = 0; x < rest.width; ++x) {
      if (!flesh(rest, x, y) || !flesh(pulled, x, y)) continue;
      int d = 0;
      for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(rest.at(x, y, c) - pulled.at(x, y, c)));
      if (d <= 8) continue;
      ++changed;
      const bool below = y < rest.height * 0.45;
      if (d > 48) ++(below ? strongBelow : strongAbove);
      if (y < rest.height * 0.12) ++changedBase;
    }
  }
  EXPECT_GT(changed, 500);
  EXPECT_GT(strongAbove, 100);
  EXPECT_LE(strongBelow, 0.05 * strongAbove);
  EXPECT_EQ(changedBase, 0);
}

// A crush recorded mid-pull (written into the samples of a second, identical session, as the
// jaws would record one) is bruised in the review from its tick on: the same image before it,
// a purple patch where it was recorded after it, there still once the grasp has let go. It is
// put on the sphere's side that faces the camera, (19.8, -36, 16.2) mm, 45 mm from the centre,
// where the tool does not hide it as it would at the grasp.
TEST_F(ViewCommands, AReviewShowsARecordedCrushAsABruiseFromItsTimeOn) {
  const std::string db = recordSphere();
  ASSERT_EQ(run("score --scenario sphere_retract --trainee viewer --quiet --db " + db).exitCode, 0);
  const std::string sql =
      "UPDATE samples SET tool_events = tool_events | 1024, damage = 2.0, contact_x_mm = 19.8, "
      "contact_y_mm = -36.0, contact_z_mm = 16.2 WHERE session_id = 2 AND tick = 1500";
  ASSERT_EQ(std::system(("sqlite3 " + db + " \"" + sql + "\"").c_str()), 0);
  auto snapshot = [&](int session, const char* at) {
    const std::string png = path("s" + std::to_string(session) + "_" + at + ".png");
    const Result r = run("review --session " + std::to_string(session) + " --size 400x320 --db " +
                         db + " --snapshot " + png + " --at " + at);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return readPng(png);
  };
  struct Patch {
    int pixels = 0, greener = 0, x0 = 1 << 20, x1 = -1, y0 = 1 << 20, y1 = -1;
  };
  auto patch = [](const Png& clean, const Png& bruised) {
    Patch p;
    for (int y = 0; y < clean.height; ++y) {
      for (int x = 0; x < clean.width; ++x) {
        int d = 0;
        for (int c = 0; c < 3; ++c)
          d = std::max(d, std::abs(clean.at(x, y, c) - bruised.at(x, y, c)));
        if (d <= 8) continue;
        ++p.pixels;
        if (bruised.at(x, y, 1) > clean.at(x, y, 1)) ++p.greener;
        p.x0 = std::min(p.x0, x);
        p.x1 = std::max(p.x1, x);
        p.y0 = std::min(p.y0, y);
        p.y1 = std::max(p.y1, y);
      }
    }
    return p;
  };
  EXPECT_EQ(snapshot(1, "1.2").rgb, snapshot(2, "1.2").rgb);  // before the crush
  for (const char* at : {"1.8", "3.3"}) {
    SCOPED_TRACE(at);
    const Patch p = patch(snapshot(1, at), snapshot(2, at));
    EXPECT_GT(p.pixels, 30);
    EXPECT_EQ(p.greener, 0);  // darker, purple: never greener
    // One small patch: a 5 mm bruise on a 90 mm sphere filling about half the view.
    EXPECT_LT(p.x1 - p.x0, 400 / 6);
    EXPECT_LT(p.y1 - p.y0, 320 / 6);
    // About the middle of the view, where that side of the sphere is.
    EXPECT_GT(p.x0, 400 / 3);
    EXPECT_LT(p.x1, 2 * 400 / 3);
    EXPECT_GT(p.y0, 320 / 4);
    EXPECT_LT(p.y1, 3 * 320 / 4);
  }
}

// A session synced to the centre reviews from there as from its station: the same pixels.
TEST_F(ViewCommands, ASessionReviewedFromTheCentreLooksAsOnItsStation) {
  const PostgresServer server;
  const std::string db = recordSphere();
  const std::string url = "'" + server.url() + "'";
  Result r = run("sync --quiet --server " + url + " --db " + db);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = run("sessions --db " + db + " --json " + path("sessions.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const std::string uuid = readJson(path("sessions.json"))[0]["uuid"].get<std::string>();
  for (const char* at : {"0.5", "1.2"}) {
    const std::string local = path(std::string("local_") + at + ".png");
    const std::string remote = path(std::string("centre_") + at + ".png");
    r = run("review --session 1 --size 320x256 --db " + db + " --snapshot " + local + " --at " +
            at);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    r = run("review --session " + uuid + " --size 320x256 --server " + url + " --snapshot " +
            remote + " --at " + at);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const Png a = readPng(local), b = readPng(remote);
    ASSERT_EQ(a.rgb.size(), b.rgb.size());
    EXPECT_GT(fleshPixels(a), 1000);
    EXPECT_TRUE(a.rgb == b.rgb) << "the centre's review differs at " << at << " s";
  }
}

TEST_F(ViewCommands, TimelineSeeksTheSampleAtOrBeforeTheTime) {
  const std::string db = recordSphere();
  const Result r = run("review --session 1 --size 160x128 --db " + db + " --snapshot " +
                       path("s.png") + " --at 1.2345");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // 1 kHz samples from t = 0: the one at or before 1.2345 s is sample 1234.
  EXPECT_NE(r.output.find("at 1.234 s (sample 1234"), std::string::npos) << r.output;
  const Result end = run("review --session 1 --size 160x128 --db " + db + " --snapshot " +
                         path("e.png") + " --at 2");
  ASSERT_EQ(end.exitCode, 0) << end.output;
  EXPECT_NE(end.output.find("(sample 2000"), std::string::npos) << end.output;
}

TEST_F(ViewCommands, VideoIsOggTheoraWithAFramePerStep) {
  const std::string db = recordSphere();
  const Result r =
      run("review --session 1 --size 160x128 --fps 10 --db " + db + " --video " + path("v.ogv"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // 3.5 s of session (the careful sphere_retract script) at 10 fps: frames at 0, 0.1, ..., 3.5.
  EXPECT_NE(r.output.find("36 frames at 10 fps"), std::string::npos) << r.output;
  std::ifstream in(path("v.ogv"), std::ios::binary);
  std::string head(256, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  EXPECT_EQ(head.substr(0, 4), "OggS");
  EXPECT_NE(head.find("theora"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(path("v.ogv")), 2000u);
}

TEST_F(ViewCommands, ScoreWritesKeyFramesOfRestPullAndTwist) {
  const Result r =
      run("score --scenario liver_pull_twist --trainee k --quiet --size 320x256 --lattice "
          "--db " +
          path("k.db") + " --images " + path("frames") + " --json " + path("k.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const nlohmann::json j = readJson(path("k.json"));
  std::vector<std::string> names;
  for (const auto& p : j["key_frames"]) {
    names.push_back(std::filesystem::path(p.get<std::string>()).stem().string());
    EXPECT_TRUE(std::filesystem::exists(p.get<std::string>()));
  }
  EXPECT_EQ(names, (std::vector<std::string>{"rest", "pulled", "twisted", "peak_force", "end"}));
  const Png rest = readPng(path("frames/rest.png"));
  const Png twisted = readPng(path("frames/twisted.png"));
  EXPECT_EQ(rest.width, 320);
  EXPECT_NE(rest.rgb, twisted.rgb);
  // The lattice overlay (cyan, asked for) is on in the twisted frame, not at rest.
  auto cyan = [](const Png& p) {
    int n = 0;
    for (int i = 0; i < p.width * p.height; ++i) {
      if (p.rgb[3 * i + 1] > p.rgb[3 * i] + 60 && p.rgb[3 * i + 2] > p.rgb[3 * i] + 60) ++n;
    }
    return n;
  };
  EXPECT_GT(cyan(twisted), 50);
  EXPECT_LT(cyan(rest), 5);
}

TEST_F(ViewCommands, MouseSessionRecordsItsDeviceAndReplaysThroughIt) {
  const Result r =
      run("train --device mouse --offscreen --seconds 0.3 --size 64x64 --scenario "
          "sphere_retract --trainee m --db " +
          path("m.db"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // The replay takes the recorded figures: a workspace 60 mm beyond the sphere (radius 45).
  const Result replay = run("score --replay 1 --trainee r --quiet --db " + path("m.db") +
                            " --json " + path("r.json"));
  ASSERT_EQ(replay.exitCode, 0) << replay.output;
  const Result sessions = run("sessions --db " + path("m.db") + " --json " + path("s.json"));
  ASSERT_EQ(sessions.exitCode, 0) << sessions.output;
  const nlohmann::json listed = readJson(path("s.json"));
  ASSERT_GE(listed.size(), 2u);
  EXPECT_EQ(listed[0]["device"], "mouse: PHANToM Premium 1.5 limits") << listed.dump();
  // The replay renders through the recorded device, and records the same figures again.
  EXPECT_EQ(listed[1]["device"], "scripted: PHANToM Premium 1.5 limits") << listed.dump();
  // An offscreen mouse has no window to quit from.
  const Result endless = run("train --device mouse --offscreen --size 64x64");
  EXPECT_EQ(endless.exitCode, 2);
  EXPECT_NE(endless.output.find("give --seconds"), std::string::npos) << endless.output;
}

TEST_F(ViewCommands, KeyFramesWithoutTheLatticeAndABadSnapshotPathLosesNothing) {
  const Result r =
      run("score --scenario liver_pull_twist --trainee k --quiet --size 640x512 "
          "--no-lattice --db " +
          path("k.db") + " --images " + path("frames"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const Png twisted = readPng(path("frames/twisted.png"));
  int cyan = 0;
  for (int i = 0; i < twisted.width * twisted.height; ++i) {
    if (twisted.rgb[3 * i + 1] > twisted.rgb[3 * i] + 60 &&
        twisted.rgb[3 * i + 2] > twisted.rgb[3 * i] + 60) {
      ++cyan;
    }
  }
  EXPECT_LT(cyan, 5);
  // The task's overlays are in the report's frames as in the trainer: the target's yellow
  // marker and ring, and the twist's arc filling in green once the tissue has turned (the
  // force bar's green, bottom left, left out).
  const Png rest = readPng(path("frames/rest.png"));
  auto count = [](const Png& p, auto&& is) {
    int n = 0;
    for (int y = 0; y < p.height; ++y) {
      for (int x = 0; x < p.width; ++x) {
        if (y < p.height * 0.12 && x < p.width * 0.36) continue;
        n += is(&p.rgb[3 * (y * p.width + x)]);
      }
    }
    return n;
  };
  auto yellow = [](const unsigned char* c) { return c[0] > 200 && c[1] > 170 && c[2] < 90; };
  auto green = [](const unsigned char* c) { return c[1] > 200 && c[0] < 120 && c[2] < 140; };
  EXPECT_GT(count(rest, yellow), 60);
  EXPECT_GT(count(twisted, yellow), 60);
  EXPECT_GT(count(twisted, green), count(rest, green) + 40);
  // A snapshot that cannot be written fails before a session is begun.
  const Result bad =
      run("train --device script --scenario sphere_retract --trainee t --size "
          "64x64 --snapshot /nonexistent/w.png --db " +
          path("t.db"));
  EXPECT_EQ(bad.exitCode, 2);
  EXPECT_NE(bad.output.find("/nonexistent/w.png"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(path("t.db")));
  // Key frames into a folder that cannot be made fail before the run too.
  const Result folder = run("score --scenario sphere_retract --trainee k --quiet --db " +
                            path("f.db") + " --images /proc/frames");
  EXPECT_EQ(folder.exitCode, 2);
  EXPECT_NE(folder.output.find("/proc/frames"), std::string::npos) << folder.output;
}

TEST_F(ViewCommands, BenchQuickWritesEverySectionAndTheReport) {
  const Result r = run("bench --quick --json " + path("b.json") + " --report " + path("report"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const nlohmann::json j = readJson(path("b.json"));
  for (const char* section :
       {"paper_tables", "conventional_vs_method", "speed_vs_error", "mesh_size_independence",
        "stability", "servo_period", "local_vs_whole"}) {
    EXPECT_TRUE(j.contains(section)) << section;
  }
  EXPECT_TRUE(j["quick"].get<bool>());
  EXPECT_EQ(j["paper_tables"]["rows"].size(), 3u);  // 2^3, 4^3, 8^3
  EXPECT_FALSE(j["speed_vs_error"]["points"].empty());
  EXPECT_EQ(j["speed_vs_error"]["analytic"].size(), 2u);
  EXPECT_EQ(j["stability"]["total"].get<int>(), 10);
  EXPECT_EQ(j["servo_period"]["samples_lost"].get<long long>(), 0);
  EXPECT_GT(j["servo_period"]["period"]["p50_us"].get<double>(), 0.0);
  // The report names every section and shows its plots.
  std::ifstream in(path("report/report.md"));
  const std::string md((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* heading : {"## 1.", "## 2.", "## 3.", "## 4.", "## 5.", "## 6.", "## 7."}) {
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  }
  for (const char* plot : {"paper_tables.png", "pareto.png"}) {
    EXPECT_NE(md.find(plot), std::string::npos);
    const Png png = readPng(path(std::string("report/") + plot));
    EXPECT_EQ(png.width, 900) << plot;
    EXPECT_EQ(png.height, 560) << plot;
  }
}

TEST_F(ViewCommands, BadInputGetsAClearErrorAndExitCode) {
  const std::string db = recordSphere();
  Result r = run("review --session 1 --db " + db + " --snapshot " + path("x.png") + " --at 30");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find("--at 30 is outside session 1"), std::string::npos) << r.output;
  r = run("review --session 1 --db " + db + " --snapshot /nonexistent/x.png --at 0");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find("/nonexistent/x.png"), std::string::npos) << r.output;
  r = run("review --session 9 --db " + db + " --snapshot " + path("x.png") + " --at 0");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find(db), std::string::npos) << r.output;
  r = run("review --session 1 --db " + db + " --size 12by9 --snapshot " + path("x.png") +
          " --at 0");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find("--size 12by9"), std::string::npos) << r.output;
  r = run("review --session 1 --db " + db + " --stereo 3d --snapshot " + path("x.png") + " --at 0");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find("'3d'"), std::string::npos) << r.output;
  r = run("review --session 1 --db " + db + " --video " + path("none/v.ogv"));
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find(path("none/v.ogv")), std::string::npos) << r.output;
  // Without a display: a message that says so, not VTK's abort.
  r = runPalpa("review --session 1 --db " + db + " --snapshot " + path("x.png") + " --at 0",
               "DISPLAY=");
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.output.find("no X display"), std::string::npos) << r.output;
  r = run("train --device script --size 64x64 --trainee only");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.output.find("--trainee and --scenario together"), std::string::npos) << r.output;
  // Two PHANToMs: accepted, and refused as one is by a build without OpenHaptics (or, with
  // it, for want of one scheduler callback for both).
  r = run("train --device phantom,phantom --offscreen --seconds 1 --size 64x64");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_TRUE(r.output.find("this build has no OpenHaptics") != std::string::npos ||
              r.output.find("one HD scheduler callback") != std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("not in"), std::string::npos) << r.output;  // CLI11's refusal
}

}  // namespace
}  // namespace palpa::test
