#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/mesh_bvh.h"
#include "palpa/core/servo_sample.h"
#include "palpa/data/key_frames.h"
#include "palpa/haptics/device_info.h"
#include "palpa/haptics/replay_capture.h"
#include "palpa/haptics/servo_loop.h"
#include "palpa/ui/bruise.h"
#include "palpa/ui/lattice_scene.h"
#include "palpa/ui/organ_view.h"
#include "task_view.h"

namespace palpa::app {

// Puts a replayed tick on the view: the surface following the frame's lattice (or at rest),
// and from `sample` the tool, the force on the hand, and the HUD with `hud`'s other fields;
// with a task, its progress, countdown and (the recorded tool free) cues from the recorded
// samples[index], the sample the frame replays.
void showFrame(ui::OrganView& view, ui::LatticeScene& scene, const haptics::CapturedFrame& frame,
               const core::ServoSample& sample, ui::HudState hud, const TaskReplay* task = nullptr,
               std::size_t index = 0);

// The tray under the organ at its support's height, where the tools glue it there.
void showSupport(ui::OrganView& view, const haptics::ToolSettings& tools);

// An offscreen view of an organ for replayed frames, framed at rest.
struct OffscreenView {
  OffscreenView(ui::ViewOptions options, const core::TriangleMesh& mesh, bool lattice = true);
  ui::OrganView view;
  ui::LatticeScene scene;
};

// What a replay needs to reproduce a run's lattice states.
struct ReplaySource {
  const core::TriangleMesh* mesh = nullptr;
  const core::MeshBvh* bvh = nullptr;
  haptics::ToolSettings tools;
  haptics::ServoSettings servo;
  haptics::DeviceInfo device;
  const std::vector<core::ServoSample>* samples = nullptr;
  std::string scenario;                  // for the HUD
  const data::Scenario* task = nullptr;  // its overlays, if given
};
// The session's bruises, from its recorded crushes and tears: each where the jaws held
// (contact_mm) on the surface as the replay shows it on that tick, taken back to the organ at
// rest (ui::restPointOf), so that it moves with the tissue and stays for the rest of the replay.
struct SessionBruises {
  std::vector<std::uint64_t> ticks;  // each bruise's sample index, ascending
  std::vector<ui::Bruise> bruises;
  // The bruises of samples [0, tick]: what the view shows at that sample.
  std::span<const ui::Bruise> upTo(std::uint64_t tick) const;
};
// Replays up to the last crush or tear (none: nothing to replay).
SessionBruises sessionBruises(const ReplaySource& source);

// Creates the key frames' folder; throws LoadError naming it when that fails.
void makeKeyFrameFolder(const std::string& dir);
// Renders the key frames offscreen into dir/NAME.png (the folder is created) and returns the
// paths. Throws LoadError naming the folder or file when it cannot be written.
std::vector<std::string> writeKeyFrames(const ReplaySource& source, const std::string& dir,
                                        const ui::ViewOptions& options, bool lattice = true);

}  // namespace palpa::app
