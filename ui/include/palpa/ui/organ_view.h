#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "palpa/core/lattice.h"
#include "palpa/core/pose.h"
#include "palpa/core/triangle_mesh.h"
#include "palpa/ui/bruise.h"
#include "palpa/ui/stereo_mode.h"
#include "palpa/ui/task_marker.h"
#include "palpa/ui/tool_cues.h"

class vtkRenderWindow;
class vtkRenderer;

namespace palpa::ui {

// Throws std::runtime_error, saying how to get one, when there is no X display to render
// through (VTK would abort the process).
void requireDisplay();

struct ViewOptions {
  int width = 1280;  // [pixels]
  int height = 1024;
  bool offscreen = false;  // no window on screen: snapshots, video, key frames
  StereoMode stereo = StereoMode::Off;
  std::string title = "Palpa";
  // The bottom share of the window left free for a chart (review); 0: the view fills it.
  double chartShare = 0.0;
};

// The lattice as the overlay draws it, after the paper's Fig. 8: the cells' edges as a
// wireframe and a sphere on each fixed node; the operation node is marked apart.
struct LatticeOverlay {
  std::vector<std::array<int, 2>> edges;  // node pairs one cell edge apart
  std::vector<int> fixedNodes;
  int operationNode = -1;
  double cellSize_mm = 0.0;
};
LatticeOverlay makeLatticeOverlay(const core::Lattice& lattice);

// The organ's colour at rest point p [mm]: the flesh with a mild mottling that the surface
// carries as it moves, so that its motion shows (RGB in [0, 1]).
Eigen::Vector3d fleshColour(const Eigen::Vector3d& p);

// The tools the view draws: the left hand's, and the right's in a two-handed session.
inline constexpr int kMaxToolHands = 2;

// A second hand's readout in the HUD (a two-handed session's right hand).
struct HandReadout {
  double force_N = std::numeric_limits<double>::quiet_NaN();  // on the hand; NaN: no such hand
  double tissueForce_N = std::numeric_limits<double>::quiet_NaN();  // before safety
  double torque_Nmm = 0.0;
  std::string tool;  // its tool's state
};

// What the HUD prints. NaN hides a field (no scenario, no rate yet). With a right hand (its
// force finite) the force lines name both hands, each with its tool's state.
struct HudState {
  std::string instruction;                                        // the task in one line
  double timeLeft_s = std::numeric_limits<double>::quiet_NaN();   // of the time limit; < 0: over
  double distance_mm = std::numeric_limits<double>::quiet_NaN();  // the depth gauge: tip to surface
  bool inReach = false;                                           // within the capture distance
  double safeForce_N = std::numeric_limits<double>::quiet_NaN();  // the force bar's tick
  // The tissue's force, before the device's safety, which the rubric scores and the bar shows
  // (NaN: the bar shows force_N).
  double tissueForce_N = std::numeric_limits<double>::quiet_NaN();
  double force_N = 0.0;     // on the hand
  double torque_Nmm = 0.0;  // on the hand
  double hapticRate_Hz = std::numeric_limits<double>::quiet_NaN();
  double fps = std::numeric_limits<double>::quiet_NaN();
  double time_s = std::numeric_limits<double>::quiet_NaN();
  double progress = std::numeric_limits<double>::quiet_NaN();  // 0..1 of the scenario's task
  std::string scenario;
  std::string tool;    // the tool's state: free, grasping, ... (the left's, with two hands)
  std::string notice;  // one line, e.g. the stereo fallback
  HandReadout right;   // the right hand's, in a two-handed session
};
std::string hudText(const HudState& hud);

// The 3D view: the organ smooth shaded, the tool cursor, the lattice overlay and the force
// arrow (drawn over the organ, in a layer above it), and the HUD, in one VTK render window, in
// any stereo mode. Quad-buffer stereo falls back to
// anaglyph, with a notice, where the display offers no stereo visual (and always offscreen).
// UI thread only.
class OrganView {
 public:
  // Throws std::runtime_error when there is no X display to render through.
  explicit OrganView(const ViewOptions& options);
  ~OrganView();
  OrganView(const OrganView&) = delete;
  OrganView& operator=(const OrganView&) = delete;

  // A new topology (the organ at rest, or the subdivided one of a grasp): 3 x #vertices.
  void setSurface(const core::TriangleMesh& topology, const Eigen::Matrix3Xd& positions,
                  const Eigen::Matrix3Xd& normals);
  // The same topology moved: positions and unit normals, 3 x #vertices.
  void moveSurface(const Eigen::Matrix3Xd& positions, const Eigen::Matrix3Xd& normals);
  // The session's bruises so far, on the organ at rest: kept across surfaces (a grasp's
  // subdivision, the organ at rest again) and coloured into each. A bruise spreads its radius,
  // or twice the distance to the nearest vertex where the mesh is coarser, so that it always
  // shows. The same list again costs nothing.
  void setBruises(std::span<const Bruise> bruises);
  // The lattice to overlay (null: none), then its node positions (the first `count` columns).
  void setLattice(const LatticeOverlay* overlay);
  void moveLattice(const Eigen::Matrix3Xd& nodes, int count);
  void showLattice(bool shown);
  bool latticeShown() const noexcept { return m_latticeShown; }
  // A hand's tool (0 the left, a one-handed session's only; 1 the right, in its own shaft
  // colour) at `tip`, its jaws closed or not; a hand's tool is drawn once it is set. With cues
  // (the tool free), the tip turns green within the capture distance and its shadow falls on
  // the organ, darker and tighter the closer the tip; without, no shadow.
  void setTool(const core::Pose& tip, bool closed, const ToolCues* cues = nullptr, int hand = 0);
  // The tips of the tools drawn, the left's first, as their actors place them [mm].
  std::vector<Eigen::Vector3d> toolTips() const;
  // The scenario's task (null: none) and the share of it done, 0..1 (NaN: none yet).
  void setTask(const TaskMarker* task);
  void setTaskProgress(double progress);
  // One line in large type at the top of the view (empty: none), e.g. "too far: 11 mm".
  void setMessage(const std::string& message);
  // The tray the organ rests in, at the height below which its surface is glued [mm] (NaN:
  // none): a plane under it, so that how the organ is held shows.
  void setSupport(double z_mm);
  // The end-of-session score card in the middle of the view (empty text: none).
  void setScoreCard(const std::string& text);
  // The force on a hand [mN], drawn at its tool's tip, 10 mm per N, in its hand's colour.
  void setForce(const Eigen::Vector3d& at_mm, const Eigen::Vector3d& force_mN, int hand = 0);
  void setHud(const HudState& hud);
  // Frames the organ at rest from the front-right, above, with +z up.
  void fitCamera();
  void render();
  // The window's image as PNG; throws LoadError naming the path when it cannot be written.
  void saveImage(const std::string& pngPath);

  StereoMode stereo() const noexcept { return m_stereo; }
  const std::string& stereoNotice() const noexcept { return m_notice; }
  const ViewOptions& options() const noexcept { return m_options; }
  // For the interactive windows, the chart and the video writer (ui only).
  vtkRenderWindow* window() noexcept;
  vtkRenderer* renderer() noexcept;

 private:
  void colourSurface();  // the flesh and the bruises into the surface's vertex colours

  struct Impl;
  std::unique_ptr<Impl> m_impl;
  ViewOptions m_options;
  StereoMode m_stereo = StereoMode::Off;
  std::string m_notice;
  bool m_latticeShown = true;
};

}  // namespace palpa::ui
