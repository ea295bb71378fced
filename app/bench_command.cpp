#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "bench/bench_sections.h"
#include "commands.h"
#include "json_file.h"
#include "palpa/core/load_error.h"
#include "palpa/ui/organ_view.h"
#include "palpa/ui/plot_image.h"

namespace palpa::app {
namespace {

using nlohmann::json;

struct BenchCommandOptions {
  bool quick = false;
  std::string only;  // one section's name, or all
  std::string jsonPath;
  std::string reportDir;
};

// A number for a Markdown cell: 3 significant digits, "-" for null or NaN.
std::string cell(const json& v, const char* format = "%.3g") {
  if (!v.is_number()) return v.is_string() ? v.get<std::string>() : "-";
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "-";
  char text[48];
  std::snprintf(text, sizeof text, format, x);
  return text;
}

std::string machine() {
  std::string model = "unknown processor";
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " threads";
}

std::string today() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d", std::gmtime(&now));
  return text;
}

std::vector<double> column(const json& rows, const char* key) {
  std::vector<double> out;
  for (const json& r : rows) {
    out.push_back(r.contains(key) && r[key].is_number() ? r[key].get<double>() : std::nan(""));
  }
  return out;
}

// Section 3's force error against the FEM reference against the step's time, as Markdown.
std::string femParetoTable(const json& fem) {
  std::string md =
      "| case | configuration | cell [mm] | region cell [mm] | nodes | stiffness | "
      "FEM | force error [%] | step median [us] | p99 [us] | Pareto |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& p : fem["points"]) {
    md += "| " + p["scene"].get<std::string>() + " " + p["load"].get<std::string>() + ", jaw " +
          cell(p["jaw_radius_mm"], "%.0f") + " mm | " + p["configuration"].get<std::string>() +
          " | " + cell(p["cell_size_mm"]) + " | " + cell(p["region_cell_mm"]) + " | " +
          cell(p["nodes"], "%.0f") + " | " + cell(p["stiffness"]) + " " +
          p["unit"].get<std::string>() + " | " + cell(p["fem"]) + " | " +
          cell(p["force_error_pct"], "%+.1f") + " | " + cell(p["step_median_us"], "%.0f") + " | " +
          cell(p["step_p99_us"], "%.0f") + " | " + (p["pareto"].get<bool>() ? "yes" : "") + " |\n";
  }
  return md;
}

// Section 7 as Markdown: the two models' sizes, times and forces.
std::string localVsWholeTable(const json& lw) {
  std::string md = "| " + lw.value("organ", "") +
                   " | cells | nodes | held by | step [us] | surface vertices | surface [us] | "
                   "force at " +
                   cell(lw["pull_mm"]) + " mm [mN] |\n|---|---|---|---|---|---|---|---|\n";
  for (const char* side : {"local", "whole", "whole_supported"}) {
    const json& x = lw[side];
    md += std::string("| ") + side + " | " + cell(x["cells"], "%.0f") + " | " +
          cell(x["nodes"], "%.0f") + " | " + x.value("held_by", "-") + " | " + cell(x["step_us"]) +
          " | " + cell(x["surface_vertices"], "%.0f") + " | " + cell(x["surface_us"]) + " | " +
          cell(x["force_mN"]) + " |\n";
  }
  md += "\nThe local lattice steps " + cell(lw["step_speedup"], "%.0f") +
        " times faster, and the region-only interpolation " + cell(lw["surface_speedup"], "%.0f") +
        " times faster, than the whole organ; its force differs by " +
        cell(lw["force_diff_pct"], "%+.1f") + "% from the whole organ's held by its support (" +
        cell(lw["force_diff_anchored_pct"], "%+.1f") + "% from the far-side anchored one's).\n";
  return md;
}

// The Markdown report and its plots (PNG, VTK charts offscreen) from the bench's JSON.
void writeReport(const json& j, const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw LoadError(dir, 0, "cannot create the folder: " + error.message());
  const std::filesystem::path root(dir);
  std::ofstream md(root / "report.md");
  if (!md) throw LoadError((root / "report.md").string(), 0, "cannot write the report");
  md << "# Palpa bench report\n\n"
     << "Measured " << j["date"].get<std::string>() << " on " << j["machine"].get<std::string>()
     << (j["quick"].get<bool>() ? " (`--quick`: small sizes, few repetitions)" : "")
     << ", by `palpa bench" << (j["quick"].get<bool>() ? " --quick" : "")
     << "`. Times are medians.\n\n";

  const json& t = j["paper_tables"];
  md << "## 1. The paper's Tables 1 and 2, remeasured\n\n"
     << "| cells | step [us] | paper [ms] | x | surface [us] | paper [ms] | x | total [us] | "
        "paper [ms] | x | build [ms] | paper [ms] | x |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : t["rows"]) {
    md << "| " << r["n"].get<int>() << "^3 | " << cell(r["step_us"]) << " | "
       << cell(r["paper_step_ms"]) << " | " << cell(r["step_speedup"], "%.0f") << " | "
       << cell(r["surface_us"]) << " | " << cell(r["paper_surface_ms"]) << " | "
       << cell(r["surface_speedup"], "%.0f") << " | " << cell(r["total_us"]) << " | "
       << cell(r["paper_total_ms"]) << " | " << cell(r["total_speedup"], "%.0f") << " | "
       << cell(r["build_ms"]) << " | " << cell(r["paper_build_ms"]) << " | "
       << cell(r["build_speedup"], "%.0f") << " |\n";
  }
  {
    ui::PlotSpec plot;
    plot.title = "Spring-model cycle against the paper (Table 1)";
    plot.xTitle = "cells per side n";
    plot.yTitle = "time [ms]";
    plot.logY = true;
    const std::vector<double> n = column(t["rows"], "n");
    std::vector<double> step = column(t["rows"], "step_us"),
                        surface = column(t["rows"], "surface_us");
    for (double& v : step) v *= 1e-3;
    for (double& v : surface) v *= 1e-3;
    plot.series = {{"paper, step", n, column(t["rows"], "paper_step_ms"), false},
                   {"Palpa, step", n, step, false},
                   {"paper, surface", n, column(t["rows"], "paper_surface_ms"), false},
                   {"Palpa, surface", n, surface, false}};
    ui::writePlotImage(plot, (root / "paper_tables.png").string());
    md << "\n![Table 1](paper_tables.png)\n\n";
  }

  const json& c = j["conventional_vs_method"];
  md << "## 2. The conventional model against the method\n\n"
     << "| N | N^3 lattice [us] | 4^3 + Coons [us] | x | surface RMS [mm] | max [mm] | "
        "force, N^3 [mN] | force, method [mN] | rel. diff "
        "|\n|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : c["rows"]) {
    md << "| " << r["N"].get<int>() << " | " << cell(r["conventional_step_us"]) << " | "
       << cell(r["method_step_us"]) << " | " << cell(r["speedup"], "%.1f") << " | "
       << cell(r["surface_rms_mm"]) << " | " << cell(r["surface_max_mm"]) << " | "
       << cell(r["force_conventional_mN"]) << " | " << cell(r["force_method_mN"]) << " | "
       << cell(r["force_rel_diff"]) << " |\n";
  }

  const json& s = j["speed_vs_error"];
  md << "\n## 3. Speed against error\n\n"
     << s.value("scene", "") << "; reference: " << cell(s["reference"]["cell_mm"]) << " mm cells, "
     << cell(s["reference"]["force_mN"])
     << " mN.\n\n| cell [mm] | interpolant | step [us] | surface [us] | force [mN] | force "
        "error | surface RMS [mm] | max [mm] |\n|---|---|---|---|---|---|---|---|\n";
  for (const json& p : s["points"]) {
    md << "| " << cell(p["cell_mm"]) << " | " << p["interpolant"].get<std::string>() << " | "
       << cell(p["step_us"]) << " | " << cell(p["surface_us"]) << " | " << cell(p["force_mN"])
       << " | " << cell(p["force_error_rel"]) << " | " << cell(p["surface_rms_mm"]) << " | "
       << cell(p["surface_max_mm"]) << " |\n";
  }
  md << "\n| analytic case | cell [mm] | expected [mN] | measured [mN] | rel. error | formula |\n"
     << "|---|---|---|---|---|---|\n";
  for (const json& a : s["analytic"]) {
    md << "| " << a["case"].get<std::string>() << " | " << cell(a["cell_mm"]) << " | "
       << cell(a["expected_mN"]) << " | " << cell(a["measured_mN"]) << " | " << cell(a["rel_error"])
       << " | " << a.value("formula", "") << " |\n";
  }
  {
    ui::PlotSpec plot;
    plot.title = "Surface error against the step's cost (Pareto)";
    plot.xTitle = "lattice step + surface update [us]";
    plot.yTitle = "surface RMS error [mm]";
    plot.logX = true;
    for (const char* kind : {"coons", "coons-paper", "trilinear"}) {
      ui::PlotSeries series{kind, {}, {}, true};
      for (const json& p : s["points"]) {
        if (p["interpolant"] != kind) continue;
        series.x.push_back(p["step_us"].get<double>() + p["surface_us"].get<double>());
        series.y.push_back(p["surface_rms_mm"].get<double>());
      }
      plot.series.push_back(series);
    }
    ui::writePlotImage(plot, (root / "pareto.png").string());
    md << "\n![Pareto](pareto.png)\n\n";
  }
  {
    const json& fem = s["fem"];
    md << "Force error against the finite-element reference (" << fem.value("force", "")
       << ") against the step's time (" << fem.value("step_timing", "")
       << "); Pareto: " << fem.value("pareto", "") << ".\n\n"
       << femParetoTable(fem);
    ui::PlotSpec plot;
    plot.title = "Force error against the FEM reference against the step's time (Pareto)";
    plot.xTitle = "step median [us]";
    plot.yTitle = "|force error| [%]";
    plot.logX = true;
    plot.logY = true;  // the paper's errors reach thousands of %, the corrected a few
    for (const char* configuration : {"paper", "corrected"}) {
      ui::PlotSeries series{configuration, {}, {}, true};
      for (const json& p : fem["points"]) {
        if (p["configuration"] != configuration) continue;
        series.x.push_back(p["step_median_us"].get<double>());
        series.y.push_back(std::abs(p["force_error_pct"].get<double>()));
      }
      plot.series.push_back(series);
    }
    ui::writePlotImage(plot, (root / "pareto_fem.png").string());
    md << "\n![Pareto against the FEM reference](pareto_fem.png)\n\n";
  }

  const json& m = j["mesh_size_independence"];
  md << "## 4. Mesh-size independence (Fig. 12)\n\n"
     << "A " << cell(m["pull_mm"]) << " mm pull on the sphere with " << cell(m["coarse_cell_mm"])
     << " mm and " << cell(m["fine_cell_mm"]) << " mm cells: forces " << cell(m["force_coarse_mN"])
     << " and " << cell(m["force_fine_mN"]) << " mN (" << cell(m["force_rel_diff"])
     << " apart), surfaces " << cell(m["shape_rms_mm"]) << " mm RMS and " << cell(m["shape_max_mm"])
     << " mm at most apart.\n\n";

  const json& st = j["stability"];
  md << "## 5. Stability on hard cases\n\n| case | pass | max energy [uJ] | max force [mN] | "
        "NaN steps | steps | criterion |\n|---|---|---|---|---|---|---|\n";
  for (const json& k : st["cases"]) {
    md << "| " << k["name"].get<std::string>() << " | " << (k["pass"].get<bool>() ? "pass" : "FAIL")
       << " | " << cell(k["max_energy_uJ"]) << " | " << cell(k["max_force_mN"]) << " | "
       << k["nan_count"].get<long long>() << " | " << k["steps"].get<long long>() << " | "
       << k.value("criterion", "") << " |\n";
  }
  md << "\n"
     << st["passed"].get<int>() << " of " << st["total"].get<int>()
     << " pass; the worst case: " << st.value("worst", "-") << ".\n\n";

  const json& sp = j["servo_period"];
  md << "## 6. The haptic loop with rendering and recording\n\n"
     << cell(sp["seconds"], "%.1f") << " s at " << cell(sp["rate_hz"], "%.1f")
     << " Hz, a busy Coons renderer and the SQLite recorder beside it"
     << (sp["realtime_priority"].get<bool>() ? ", SCHED_FIFO" : ", normal priority")
     << ".\n\n| period p50 [us] | p99 | p99.9 | max | missed ticks | ring overflows | samples "
        "lost |\n|---|---|---|---|---|---|---|\n| "
     << cell(sp["period"]["p50_us"], "%.0f") << " | " << cell(sp["period"]["p99_us"], "%.0f")
     << " | " << cell(sp["period"]["p999_us"], "%.0f") << " | "
     << cell(sp["period"]["max_us"], "%.0f") << " | " << sp["missed_ticks"].get<long long>()
     << " | " << sp["ring_overflows"].get<long long>() << " | "
     << sp["samples_lost"].get<long long>() << " |\n\n";

  md << "## 7. What modelling only what the scene needs buys\n\n"
     << localVsWholeTable(j["local_vs_whole"]);

  md << "## 8. The jaws' thresholds\n\nScripted ramps through the servo loop on the liver "
        "(its catalog entry's `jaws`).\n\n| threshold | set | reached | error [%] | within 5% "
        "|\n|---|---|---|---|---|\n";
  for (const json& r : j["jaw_thresholds"]["rows"]) {
    md << "| " << r["threshold"].get<std::string>() << " [" << r["unit"].get<std::string>()
       << "] | " << cell(r["set"]) << " | " << cell(r["reached"]) << " | " << cell(r["error_pct"])
       << " | " << (r["within_5pct"].get<bool>() ? "yes" : "NO") << " |\n";
  }
  if (!md) throw LoadError((root / "report.md").string(), 0, "write failed");
}

int runBench(const BenchCommandOptions& o) {
  if (!o.reportDir.empty()) ui::requireDisplay();  // the plots; fail before the long run
  const bench::BenchOptions options{o.quick};
  json j{{"quick", o.quick}, {"date", today()}, {"machine", machine()}};
  const std::vector<std::pair<const char*, std::function<json(const bench::BenchOptions&)>>>
      sections{{"paper_tables", bench::paperTables},
               {"conventional_vs_method", bench::conventionalVsMethod},
               {"speed_vs_error", bench::speedVsError},
               {"mesh_size_independence", bench::meshSizeIndependence},
               {"stability", bench::stability},
               {"servo_period", bench::servoPeriod},
               {"local_vs_whole", bench::localVsWhole},
               {"fem_accuracy", bench::femAccuracy},
               {"jaw_thresholds", bench::jawThresholds}};
  for (const auto& [name, run] : sections) {
    if (!o.only.empty() && o.only != name) continue;
    const auto t0 = std::chrono::steady_clock::now();
    std::fprintf(stderr, "bench: %s...", name);
    j[name] = run(options);
    std::fprintf(stderr, " %.1f s\n",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  if (!o.jsonPath.empty()) writeJsonFile(o.jsonPath, j);
  if (!o.only.empty()) {
    std::printf("%s\n", j[o.only].dump(1).c_str());
    // The tables besides, on stderr so that stdout stays the section's JSON.
    if (o.only == "speed_vs_error") {
      std::fprintf(stderr, "%s", femParetoTable(j[o.only]["fem"]).c_str());
    }
    if (o.only == "local_vs_whole") {
      std::fprintf(stderr, "%s", localVsWholeTable(j[o.only]).c_str());
    }
    return 0;
  }
  if (!o.reportDir.empty()) {
    writeReport(j, o.reportDir);
    std::printf("report: %s/report.md\n", o.reportDir.c_str());
  }
  const json& t = j["paper_tables"]["rows"];
  for (const json& r : t) {
    if (r["n"] == 4) {
      std::printf("4^3 step %s us (paper 4 ms), method total %s us (paper 8.9 ms), build %s ms\n",
                  cell(r["step_us"]).c_str(), cell(r["total_us"]).c_str(),
                  cell(r["build_ms"]).c_str());
    }
  }
  std::printf("stability: %d of %d pass; worst %s\n", j["stability"]["passed"].get<int>(),
              j["stability"]["total"].get<int>(), j["stability"].value("worst", "-").c_str());
  return j["stability"]["passed"] == j["stability"]["total"] ? 0 : 1;
}

}  // namespace

Action addBenchCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Speed against error: the paper's tables remeasured, accuracy, stability, as one "
      "report");
  auto o = std::make_shared<BenchCommandOptions>();
  cmd->add_flag("--quick", o->quick, "small sizes and few repetitions (CI: about two minutes)");
  cmd->add_option("--json", o->jsonPath, "write every section's figures as JSON");
  cmd->add_option("--report", o->reportDir, "write DIR/report.md with PNG plots");
  cmd->add_option("--only", o->only, "run one section and print its figures")
      ->check(CLI::IsMember({"paper_tables", "conventional_vs_method", "speed_vs_error",
                             "mesh_size_independence", "stability", "servo_period",
                             "local_vs_whole", "fem_accuracy", "jaw_thresholds"}))
      ->excludes("--report");
  return [o] { return runBench(*o); };
}

}  // namespace palpa::app
