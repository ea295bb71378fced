#include "palpa/haptics/replay_capture.h"

#include <algorithm>

#include "palpa/haptics/replay_device.h"

namespace palpa::haptics {

std::vector<CapturedFrame> captureReplay(const core::MeshBvh& bvh, ToolSettings tools,
                                         const ServoSettings& servo,
                                         const std::vector<core::ServoSample>& samples,
                                         const DeviceInfo& info,
                                         std::span<const std::uint64_t> ticks) {
  // The ticks to keep, in order and once each, those past the recording left out.
  std::vector<std::uint64_t> wanted;
  wanted.reserve(ticks.size());
  for (const std::uint64_t t : ticks) {
    if (t < samples.size()) wanted.push_back(t);
  }
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  std::vector<CapturedFrame> frames;
  if (wanted.empty()) return frames;
  frames.reserve(wanted.size());

  // Inline builds, each handed over on the tick the recording's was: the request's own tick
  // for a recording made offline, 1-5 ticks later for a live one. So the replay meets the same
  // lattice on the same tick.
  tools.buildBeside = false;
  // A two-handed session's review follows its left hand.
  const std::vector<ServoSample> left = handSamples(samples, 0);
  tools = replayTools(std::move(tools), left);
  tools.handoverTicks = handoverTicks(left);
  ServoSettings settings = servo;
  // Drained every tick, so a few slots do; the default's 65 s of samples would be ~13 MB.
  settings.ringCapacity = 16;
  ReplayDevice device(left, info);
  ServoLoop loop(device, bvh, tools, settings);

  // The model of the grasp being simulated, fetched once when it is handed over: a later build
  // (a probe's, say) replaces the builder's latest model while this lattice may still be the
  // one the loop steps.
  std::shared_ptr<const GraspModel> model;
  std::size_t next = 0;
  for (std::uint64_t k = 0; k <= wanted.back(); ++k) {
    loop.tick();
    core::ServoSample sample;
    loop.samples().pop(&sample, 1);

    const std::uint64_t graspId = loop.tools().graspId();
    if (graspId != 0 && (model == nullptr || model->id != graspId)) {
      std::shared_ptr<const GraspModel> latest = loop.latestModel();
      model = latest != nullptr && latest->id == graspId ? std::move(latest) : nullptr;
    }
    if (k != wanted[next]) continue;

    // The newest published lattice state; when nothing new was published since the last take,
    // the front slot still holds the current one (the loop publishes every tick while there is
    // a lattice, and once more when it is gone).
    loop.lattice().take();
    const core::LatticeSnapshot& published = loop.lattice().front();
    CapturedFrame& frame = frames.emplace_back();
    frame.tick = k;
    frame.sample = sample;
    frame.lattice.fingerRotation = published.fingerRotation;
    frame.lattice.operationNodeHeld = published.operationNodeHeld;
    frame.lattice.tick = k;
    if (published.graspId != 0 && published.nodes > 0) {
      frame.lattice.tick = published.tick;  // k itself: a lattice is published every tick
      frame.lattice.nodes = published.nodes;
      frame.lattice.graspId = published.graspId;
      frame.lattice.positions = published.positions.leftCols(published.nodes);
      if (model != nullptr && model->id == published.graspId) frame.model = model;
    } else {
      frame.lattice.positions.resize(3, 0);
    }
    if (++next == wanted.size()) break;
  }
  return frames;
}

}  // namespace palpa::haptics
