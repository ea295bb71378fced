// palpa bench's sections 1, 2 and 7 at their quick sizes: the JSON shapes the report reads,
// the paper's figures as method.md gives them, and invariants of the measured numbers. No
// timing thresholds beyond orderings that hold by orders of magnitude.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_sections.h"

namespace palpa::app::bench {
namespace {

using Json = nlohmann::json;

void expectRatio(const Json& row, const char* ratio, const char* paper_ms, const char* ours_us) {
  SCOPED_TRACE(ratio);
  ASSERT_TRUE(row[ratio].is_number());
  const double expected = 1000.0 * row[paper_ms].get<double>() / row[ours_us].get<double>();
  EXPECT_NEAR(row[ratio].get<double>(), expected, 1e-9 * expected);
}

bool positiveFinite(const Json& value) {
  return value.is_number() && std::isfinite(value.get<double>()) && value.get<double>() > 0.0;
}

TEST(PaperTables, QuickRowsMatchThePaperAndTheLattice) {
  const Json result = paperTables({.quick = true});
  std::printf("%s\n", result.dump(2).c_str());
  EXPECT_EQ(result["quick"], true);
  ASSERT_TRUE(result["repetitions"].is_number_integer());
  EXPECT_GE(result["repetitions"].get<int>(), 1);
  const Json& rows = result["rows"];
  ASSERT_EQ(rows.size(), 3u);

  // method.md, "The paper's own figures": Tables 1 and 2 [ms].
  const int sizes[] = {2, 4, 8};
  const double paperStep[] = {0.5, 4.0, 32.0};
  const double paperSurface[] = {1.3, 4.9, 19.3};
  const double paperTotal[] = {5.3, 8.9, 23.3};
  const double paperBuild[] = {132.0, 325.0, 834.0};
  for (int k = 0; k < 3; ++k) {
    const Json& row = rows[k];
    SCOPED_TRACE("n = " + std::to_string(sizes[k]));
    const int n = sizes[k];
    EXPECT_EQ(row["n"], n);
    EXPECT_EQ(row["cells"], n * n * n);
    EXPECT_EQ(row["nodes"], (n + 1) * (n + 1) * (n + 1));
    // A full block: per cell 28 pairs; unique pairs count shared edges and faces once.
    EXPECT_GT(row["springs"].get<int>(), 0);
    EXPECT_LE(row["springs"].get<int>(), 28 * n * n * n);
    // The cube surface has the paper's vertex counts, 6 n^2 + 2.
    EXPECT_EQ(row["surface_vertices"], 6 * n * n + 2);
    EXPECT_DOUBLE_EQ(row["paper_step_ms"].get<double>(), paperStep[k]);
    EXPECT_DOUBLE_EQ(row["paper_surface_ms"].get<double>(), paperSurface[k]);
    EXPECT_DOUBLE_EQ(row["paper_total_ms"].get<double>(), paperTotal[k]);
    EXPECT_DOUBLE_EQ(row["paper_build_ms"].get<double>(), paperBuild[k]);
    for (const char* key : {"step_us", "surface_us", "total_us", "build_ms"}) {
      EXPECT_TRUE(positiveFinite(row[key])) << key << " = " << row[key];
    }
    expectRatio(row, "step_speedup", "paper_step_ms", "step_us");
    expectRatio(row, "surface_speedup", "paper_surface_ms", "surface_us");
    expectRatio(row, "total_speedup", "paper_total_ms", "total_us");
    // build: both in ms.
    const double buildRatio = row["paper_build_ms"].get<double>() / row["build_ms"].get<double>();
    EXPECT_NEAR(row["build_speedup"].get<double>(), buildRatio, 1e-9 * buildRatio);
    // The method total is the 4^3 step plus this row's surface.
    EXPECT_NEAR(row["total_us"].get<double>(),
                rows[1]["step_us"].get<double>() + row["surface_us"].get<double>(),
                1e-9 * row["total_us"].get<double>());
  }
  // 512 cells against 8: far more work, whatever the machine's load.
  EXPECT_GT(rows[2]["step_us"].get<double>(), rows[0]["step_us"].get<double>());
}

TEST(ConventionalVsMethod, QuickRowsCompareOneScene) {
  const Json result = conventionalVsMethod({.quick = true});
  std::printf("%s\n", result.dump(2).c_str());
  const Json& rows = result["rows"];
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["N"], 4);
  EXPECT_EQ(rows[1]["N"], 8);
  for (const Json& row : rows) {
    SCOPED_TRACE("N = " + row["N"].dump());
    for (const char* key : {"conventional_step_us", "method_step_us", "speedup",
                            "force_conventional_mN", "force_method_mN"}) {
      EXPECT_TRUE(positiveFinite(row[key])) << key << " = " << row[key];
    }
    const double speedup =
        row["conventional_step_us"].get<double>() / row["method_step_us"].get<double>();
    EXPECT_NEAR(row["speedup"].get<double>(), speedup, 1e-9 * speedup);
    for (const char* key : {"surface_rms_mm", "surface_max_mm", "force_rel_diff"}) {
      ASSERT_TRUE(row[key].is_number()) << key;
      EXPECT_TRUE(std::isfinite(row[key].get<double>())) << key;
      EXPECT_GE(row[key].get<double>(), 0.0) << key;
    }
    EXPECT_LE(row["surface_rms_mm"].get<double>(), row["surface_max_mm"].get<double>());
  }
  // N = 4: the conventional model is the method's own lattice, so its surface is the same.
  EXPECT_LT(rows[0]["surface_max_mm"].get<double>(), 1e-9);
  EXPECT_LT(rows[0]["force_rel_diff"].get<double>(), 1e-9);
  // N = 8: a surface of that resolution differs from the 4^3 one, but by less than the pull.
  EXPECT_GT(rows[1]["surface_max_mm"].get<double>(), 0.0);
  EXPECT_LT(rows[1]["surface_rms_mm"].get<double>(), 10.0);
  // 729 nodes against 125 (+ a 386-vertex surface): slower by several times.
  EXPECT_GT(rows[1]["conventional_step_us"].get<double>(),
            rows[0]["conventional_step_us"].get<double>());
  EXPECT_GT(rows[1]["speedup"].get<double>(), 1.0);
}

TEST(LocalVsWhole, QuickLocalModelIsSmaller) {
  const Json result = localVsWhole({.quick = true});
  std::printf("%s\n", result.dump(2).c_str());
  ASSERT_TRUE(result["organ"].is_string());
  EXPECT_TRUE(result["organ"] == "liver" || result["organ"] == "sphere");
  EXPECT_GT(result["triangles"].get<int>(), 0);
  for (const char* part : {"local", "whole"}) {
    SCOPED_TRACE(part);
    const Json& model = result[part];
    for (const char* key : {"cells", "nodes", "surface_vertices"}) {
      ASSERT_TRUE(model[key].is_number_integer()) << key;
      EXPECT_GT(model[key].get<int>(), 0) << key;
    }
    EXPECT_TRUE(positiveFinite(model["step_us"]));
    EXPECT_TRUE(positiveFinite(model["surface_us"]));
  }
  const Json& local = result["local"];
  const Json& whole = result["whole"];
  EXPECT_LT(local["nodes"].get<int>(), whole["nodes"].get<int>());
  EXPECT_LT(local["cells"].get<int>(), whole["cells"].get<int>());
  EXPECT_LT(local["surface_vertices"].get<int>(), whole["surface_vertices"].get<int>());
  const double stepRatio = whole["step_us"].get<double>() / local["step_us"].get<double>();
  const double surfaceRatio = whole["surface_us"].get<double>() / local["surface_us"].get<double>();
  EXPECT_NEAR(result["step_speedup"].get<double>(), stepRatio, 1e-9 * stepRatio);
  EXPECT_NEAR(result["surface_speedup"].get<double>(), surfaceRatio, 1e-9 * surfaceRatio);
}

TEST(LocalVsWhole, QuickReportsTheForceOfTheSamePullInBoth) {
  const Json result = localVsWhole({.quick = true});
  ASSERT_TRUE(positiveFinite(result["pull_mm"]));
  for (const char* part : {"local", "whole", "whole_supported"}) {
    SCOPED_TRACE(part);
    const Json& model = result[part];
    EXPECT_TRUE(model["settled"].get<bool>());
    EXPECT_TRUE(positiveFinite(model["force_mN"]));
    // Pulled out of the organ, it pulls the hand back in.
    EXPECT_LT(model["force_z_mN"].get<double>(), 0.0);
    EXPECT_TRUE(model["held_by"].is_string());
  }
  const Json& supported = result["whole_supported"];
  // The force's reference is the same cells as the timed whole organ, held by the support.
  EXPECT_EQ(supported["cells"], result["whole"]["cells"]);
  EXPECT_EQ(supported["nodes"], result["whole"]["nodes"]);
  EXPECT_EQ(supported["fixed_nodes"].get<int>(), 0);
  // Held at its base, the organ resists along the pull (the far-side anchored one swings).
  EXPECT_LT(supported["force_z_mN"].get<double>(), -0.9 * supported["force_mN"].get<double>());
  const double local = result["local"]["force_mN"];
  auto expected = [local](const Json& other) {
    return 100.0 * (local - other["force_mN"].get<double>()) / other["force_mN"].get<double>();
  };
  for (const char* key : {"force_diff_pct", "force_diff_anchored_pct"}) {
    ASSERT_TRUE(result[key].is_number()) << key;
    EXPECT_TRUE(std::isfinite(result[key].get<double>())) << key;
  }
  EXPECT_NEAR(result["force_diff_pct"].get<double>(), expected(supported), 1e-9);
  EXPECT_NEAR(result["force_diff_anchored_pct"].get<double>(), expected(result["whole"]), 1e-9);
  // The local region's fixed faces, a cell or two from the grip, stiffen it (issue 14: the
  // paper's region boundary adds to the force): +73% on the liver.
  EXPECT_GT(result["force_diff_pct"].get<double>(), 10.0);
}

}  // namespace
}  // namespace palpa::app::bench
