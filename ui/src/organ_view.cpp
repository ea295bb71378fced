#include "palpa/ui/organ_view.h"

#include <vtkActor.h>
#include <vtkArrowSource.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCylinderSource.h>
#include <vtkDoubleArray.h>
#include <vtkGlyph3D.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRegularPolygonSource.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <vector>

#include "force_bar.h"
#include "task_overlay.h"
#include "window_png.h"
#include "x_display.h"

namespace palpa::ui {
namespace {

constexpr double kArrow_mmPerN = 10.0;
constexpr double kTipRadius_mm = 2.5;
constexpr double kFlesh[3] = {0.78, 0.36, 0.32};
// Each hand's shaft and force arrow, the left's steel and green, the right's brass and
// magenta, so that which hand is which shows at a glance; the tip's colour is its state's.
constexpr double kShaft[kMaxToolHands][3] = {{0.75, 0.78, 0.82}, {0.86, 0.70, 0.38}};
constexpr double kArrow[kMaxToolHands][3] = {{0.3, 1.0, 0.35}, {1.0, 0.4, 0.9}};
// The shadow: a disc of the tip's size spreading with the tip's height h, r = r_tip + 0.05 h,
// and fading from near black to a darker flesh by 60 mm up, as a soft light's would.
constexpr double kShadowSpread = 0.05;
constexpr double kShadowFade_mm = 60.0;

void setPoints(vtkPoints* points, const Eigen::Matrix3Xd& positions, int count) {
  points->SetNumberOfPoints(count);
  for (int i = 0; i < count; ++i) {
    points->SetPoint(i, positions(0, i), positions(1, i), positions(2, i));
  }
  points->Modified();
}

void setNormals(vtkDoubleArray* normals, const Eigen::Matrix3Xd& n) {
  normals->SetNumberOfTuples(n.cols());
  for (Eigen::Index i = 0; i < n.cols(); ++i) normals->SetTuple3(i, n(0, i), n(1, i), n(2, i));
  normals->Modified();
}

// A rigid transform (rotation q, translation p) with a uniform scale, as a VTK matrix.
void setMatrix(vtkMatrix4x4* m, const Eigen::Matrix3d& r, const Eigen::Vector3d& p) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m->SetElement(i, j, r(i, j));
    m->SetElement(i, 3, p(i));
  }
  m->Modified();
}

}  // namespace

Eigen::Vector3d fleshColour(const Eigen::Vector3d& p) {
  // Two octaves of smooth pseudo-noise, sums of plane waves in directions that share no
  // period: blotches about 30 mm across (+-12% brightness) and a 7 mm mottle (+-6%), the darker
  // parts a little bluer, as perfused tissue looks.
  const double coarse =
      (std::sin(0.21 * p.x() + 0.13 * p.y() + 0.7) + std::sin(0.17 * p.y() - 0.11 * p.z() + 1.9) +
       std::sin(0.19 * p.z() + 0.09 * p.x() + 4.1)) /
      3.0;
  const double fine =
      (std::sin(0.93 * p.x() - 0.41 * p.z() + 0.3) + std::sin(0.87 * p.y() + 0.52 * p.x() + 2.2) +
       std::sin(0.91 * p.z() + 0.47 * p.y() + 5.0)) /
      3.0;
  const double light = 1.0 + 0.12 * coarse + 0.06 * fine;
  return {std::clamp(kFlesh[0] * light, 0.0, 1.0),
          std::clamp(kFlesh[1] * light * (1.0 - 0.04 * coarse), 0.0, 1.0),
          std::clamp(kFlesh[2] * light * (1.0 - 0.02 * coarse), 0.0, 1.0)};
}

LatticeOverlay makeLatticeOverlay(const core::Lattice& lattice) {
  LatticeOverlay overlay;
  overlay.operationNode = lattice.operationNode;
  overlay.cellSize_mm = lattice.grid.cellSize;
  for (const core::Spring& s : lattice.springs) {
    const Eigen::Vector3i d = (lattice.nodeGrid[s.i] - lattice.nodeGrid[s.j]).cwiseAbs();
    if ((d.array() != 0).count() == 1) overlay.edges.push_back({s.i, s.j});  // cell edges
  }
  for (int n = 0; n < lattice.nodeCount(); ++n) {
    if (lattice.fixed[n] != 0) overlay.fixedNodes.push_back(n);
  }
  return overlay;
}

std::string hudText(const HudState& hud) {
  char line[200];
  std::string text;
  if (!hud.instruction.empty()) text += hud.instruction + "\n";
  if (std::isfinite(hud.timeLeft_s)) {
    if (hud.timeLeft_s >= 0.0) {
      std::snprintf(line, sizeof line, "time left %5.1f s\n", hud.timeLeft_s);
    } else {
      std::snprintf(line, sizeof line, "over time %5.1f s\n", -hud.timeLeft_s);
    }
    text += line;
  }
  if (std::isfinite(hud.distance_mm)) {
    std::snprintf(line, sizeof line, "tip to surface %5.1f mm%s\n", hud.distance_mm,
                  hud.inReach ? "  in reach: grasp" : "");
    text += line;
  }
  const bool twoHands = std::isfinite(hud.right.force_N);
  if (twoHands) {
    // Both hands named, each with its force and its tool's state.
    std::snprintf(line, sizeof line, "left  force %6.2f N  torque %7.1f N*mm  %s\n", hud.force_N,
                  hud.torque_Nmm, hud.tool.c_str());
    text += line;
    std::snprintf(line, sizeof line, "right force %6.2f N  torque %7.1f N*mm  %s\n",
                  hud.right.force_N, hud.right.torque_Nmm, hud.right.tool.c_str());
  } else {
    std::snprintf(line, sizeof line, "force  %6.2f N    torque %7.1f N*mm\n", hud.force_N,
                  hud.torque_Nmm);
  }
  text += line;
  if (std::isfinite(hud.hapticRate_Hz) || std::isfinite(hud.fps)) {
    std::snprintf(line, sizeof line, "haptic %6.0f Hz   view %5.0f fps\n", hud.hapticRate_Hz,
                  hud.fps);
    text += line;
  }
  if (std::isfinite(hud.time_s)) {
    std::snprintf(line, sizeof line, "t %8.3f s\n", hud.time_s);
    text += line;
  }
  if (!hud.scenario.empty()) {
    text += hud.scenario;
    if (std::isfinite(hud.progress)) {
      std::snprintf(line, sizeof line, "  progress %3.0f %%", 100.0 * hud.progress);
      text += line;
    }
    text += "\n";
  }
  if (!hud.tool.empty() && !twoHands) text += "tool " + hud.tool + "\n";
  if (!hud.notice.empty()) text += hud.notice + "\n";
  if (!text.empty()) text.pop_back();
  return text;
}

struct OrganView::Impl {
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  // The lattice overlay draws over the organ (a layer above, the same camera) rather than
  // through a translucent organ, which costs llvmpipe 40% of its frame rate at 1280 x 1024.
  vtkNew<vtkRenderer> overlay;
  // The organ.
  vtkNew<vtkPolyData> surface;
  vtkNew<vtkPoints> surfacePoints;
  vtkNew<vtkDoubleArray> surfaceNormals;
  vtkNew<vtkActor> organ;
  // The lattice overlay: edges, fixed nodes, the operation node.
  vtkNew<vtkPolyData> lattice;
  vtkNew<vtkPoints> latticePoints;
  vtkNew<vtkActor> latticeEdges;
  vtkNew<vtkPolyData> fixedNodes;
  vtkNew<vtkPoints> fixedPoints;
  vtkNew<vtkSphereSource> fixedSphere;
  vtkNew<vtkActor> fixedActor;
  vtkNew<vtkSphereSource> operationSphere;
  vtkNew<vtkActor> operationActor;
  std::vector<int> fixedIds;
  int operationNode = -1;
  // Each hand's tool, its force and its shadow on the organ: a core and, under it, a wider
  // lighter penumbra.
  struct Tool {
    vtkNew<vtkActor> tip;
    vtkNew<vtkActor> shaft;
    vtkNew<vtkMatrix4x4> toolMatrix;
    vtkNew<vtkActor> arrow;
    vtkNew<vtkMatrix4x4> arrowMatrix;
    vtkNew<vtkActor> shadow, penumbra;
    vtkNew<vtkMatrix4x4> shadowMatrix, penumbraMatrix;
  };
  Tool tools[kMaxToolHands];
  vtkNew<vtkTextActor> hud;
  vtkNew<vtkTextActor> message, card;
  vtkNew<vtkActor> tray;
  vtkNew<vtkPoints> trayPoints;
  // The surface's colours: the flesh of each vertex and its rest position (3 x #vertices),
  // and the bruises coloured over them.
  vtkNew<vtkUnsignedCharArray> colours;
  Eigen::Matrix3Xd flesh, rest;
  std::vector<Bruise> bruises;
  std::unique_ptr<TaskOverlay> task;
  std::unique_ptr<ForceBar> forceBar;
  bool haveLattice = false;
  Eigen::Vector3d restMin = Eigen::Vector3d::Zero(), restMax = Eigen::Vector3d::Zero();
};

OrganView::OrganView(const ViewOptions& options)
    : m_impl(std::make_unique<Impl>()), m_options(options), m_stereo(options.stereo) {
  requireDisplay();
  Impl& v = *m_impl;
  v.window->SetSize(options.width, options.height);
  v.window->SetWindowName(options.title.c_str());
  v.window->SetOffScreenRendering(options.offscreen ? 1 : 0);
  v.window->SetMultiSamples(0);
  v.window->SetNumberOfLayers(2);
  v.window->AddRenderer(v.renderer);
  v.window->AddRenderer(v.overlay);
  v.renderer->SetViewport(0.0, options.chartShare, 1.0, 1.0);
  v.overlay->SetViewport(0.0, options.chartShare, 1.0, 1.0);
  v.overlay->SetLayer(1);
  v.overlay->InteractiveOff();
  v.overlay->SetActiveCamera(v.renderer->GetActiveCamera());
  v.renderer->GradientBackgroundOn();
  v.renderer->SetBackground(0.10, 0.11, 0.14);
  v.renderer->SetBackground2(0.26, 0.29, 0.35);

  v.surface->SetPoints(v.surfacePoints);
  v.surfaceNormals->SetNumberOfComponents(3);
  v.surfaceNormals->SetName("Normals");
  v.surface->GetPointData()->SetNormals(v.surfaceNormals);
  vtkNew<vtkPolyDataMapper> organMapper;
  organMapper->SetInputData(v.surface);
  organMapper->SetColorModeToDirectScalars();
  organMapper->ScalarVisibilityOn();
  v.organ->SetMapper(organMapper);
  vtkProperty* flesh = v.organ->GetProperty();
  flesh->SetInterpolationToGouraud();
  flesh->SetColor(kFlesh[0], kFlesh[1], kFlesh[2]);
  flesh->SetSpecular(0.35);
  flesh->SetSpecularPower(25.0);
  v.renderer->AddActor(v.organ);

  v.lattice->SetPoints(v.latticePoints);
  vtkNew<vtkPolyDataMapper> edgeMapper;
  edgeMapper->SetInputData(v.lattice);
  v.latticeEdges->SetMapper(edgeMapper);
  v.latticeEdges->GetProperty()->SetColor(0.35, 0.95, 1.0);
  v.latticeEdges->GetProperty()->SetLineWidth(2.0);
  v.latticeEdges->GetProperty()->LightingOff();
  v.fixedNodes->SetPoints(v.fixedPoints);
  v.fixedSphere->SetThetaResolution(12);
  v.fixedSphere->SetPhiResolution(8);
  vtkNew<vtkGlyph3D> glyphs;
  glyphs->SetInputData(v.fixedNodes);
  glyphs->SetSourceConnection(v.fixedSphere->GetOutputPort());
  glyphs->ScalingOff();
  vtkNew<vtkPolyDataMapper> fixedMapper;
  fixedMapper->SetInputConnection(glyphs->GetOutputPort());
  v.fixedActor->SetMapper(fixedMapper);
  v.fixedActor->GetProperty()->SetColor(0.95, 0.85, 0.25);
  vtkNew<vtkPolyDataMapper> operationMapper;
  operationMapper->SetInputConnection(v.operationSphere->GetOutputPort());
  v.operationActor->SetMapper(operationMapper);
  v.operationActor->GetProperty()->SetColor(1.0, 0.25, 0.2);
  for (vtkActor* a : {v.latticeEdges.Get(), v.fixedActor.Get(), v.operationActor.Get()}) {
    a->VisibilityOff();
    v.overlay->AddActor(a);
  }

  // Each tool: a ball at the tip and a shaft along the stylus' +z; hidden until it is set.
  vtkNew<vtkSphereSource> ball;
  ball->SetRadius(kTipRadius_mm);
  ball->SetThetaResolution(20);
  ball->SetPhiResolution(14);
  vtkNew<vtkPolyDataMapper> ballMapper;
  ballMapper->SetInputConnection(ball->GetOutputPort());
  vtkNew<vtkCylinderSource> rod;
  rod->SetRadius(1.2);
  rod->SetHeight(50.0);
  rod->SetResolution(16);
  rod->SetCenter(0.0, 27.5, 0.0);  // along +y from the ball; turned onto +z below
  vtkNew<vtkPolyDataMapper> rodMapper;
  rodMapper->SetInputConnection(rod->GetOutputPort());
  vtkNew<vtkArrowSource> arrowSource;
  arrowSource->SetTipResolution(16);
  arrowSource->SetShaftResolution(16);
  vtkNew<vtkPolyDataMapper> arrowMapper;
  arrowMapper->SetInputConnection(arrowSource->GetOutputPort());
  vtkNew<vtkRegularPolygonSource> disc;
  disc->SetNumberOfSides(32);
  disc->SetRadius(1.0);
  disc->GeneratePolylineOff();
  vtkNew<vtkPolyDataMapper> discMapper;
  discMapper->SetInputConnection(disc->GetOutputPort());
  for (int hand = 0; hand < kMaxToolHands; ++hand) {
    Impl::Tool& t = v.tools[hand];
    t.tip->SetMapper(ballMapper);
    t.shaft->SetMapper(rodMapper);
    t.shaft->GetProperty()->SetColor(kShaft[hand][0], kShaft[hand][1], kShaft[hand][2]);
    t.shaft->GetProperty()->SetSpecular(0.6);
    t.tip->SetUserMatrix(t.toolMatrix);
    t.shaft->SetUserMatrix(t.toolMatrix);
    t.shaft->SetOrientation(90.0, 0.0, 0.0);  // +y onto +z
    v.renderer->AddActor(t.tip);
    v.renderer->AddActor(t.shaft);
    t.arrow->SetMapper(arrowMapper);
    t.arrow->SetUserMatrix(t.arrowMatrix);
    t.arrow->GetProperty()->SetColor(kArrow[hand][0], kArrow[hand][1], kArrow[hand][2]);
    t.arrow->VisibilityOff();
    v.overlay->AddActor(t.arrow);  // over the organ: the force on the hand points into it
    // Lit as the flesh is, but darker: a shadow darkens whatever light the surface gets.
    for (vtkActor* a : {t.shadow.Get(), t.penumbra.Get()}) {
      a->SetMapper(discMapper);
      a->GetProperty()->SetSpecular(0.0);
      a->VisibilityOff();
      v.renderer->AddActor(a);
    }
    t.shadow->SetUserMatrix(t.shadowMatrix);
    t.penumbra->SetUserMatrix(t.penumbraMatrix);
    setTool(core::Pose{}, false, nullptr, hand);
    t.tip->VisibilityOff();
    t.shaft->VisibilityOff();
  }

  vtkNew<vtkPolyData> trayQuad;
  vtkNew<vtkCellArray> trayCell;
  const vtkIdType trayIds[4] = {0, 1, 2, 3};
  trayCell->InsertNextCell(4, trayIds);
  v.trayPoints->SetNumberOfPoints(4);
  trayQuad->SetPoints(v.trayPoints);
  trayQuad->SetPolys(trayCell);
  vtkNew<vtkPolyDataMapper> trayMapper;
  trayMapper->SetInputData(trayQuad);
  v.tray->SetMapper(trayMapper);
  // A steel tray's grey, unlit: llvmpipe shades every fragment of a lit plane this size, which
  // cost 14% of the frame rate at 1280 x 1024.
  v.tray->GetProperty()->SetColor(0.30, 0.32, 0.35);
  v.tray->GetProperty()->LightingOff();
  v.tray->VisibilityOff();
  v.renderer->AddActor(v.tray);

  v.task = std::make_unique<TaskOverlay>(v.overlay);
  const int fontSize = std::max(12, options.height / 56);
  v.forceBar = std::make_unique<ForceBar>(v.renderer, fontSize);
  v.message->GetTextProperty()->SetFontSize(2 * fontSize);
  v.message->GetTextProperty()->SetBold(1);
  v.message->GetTextProperty()->SetColor(1.0, 0.85, 0.3);
  v.message->GetTextProperty()->SetJustificationToCentered();
  v.message->GetTextProperty()->SetVerticalJustificationToTop();
  v.message->GetTextProperty()->SetBackgroundColor(0.05, 0.05, 0.07);
  v.message->GetTextProperty()->SetBackgroundOpacity(0.75);
  v.message->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  v.message->SetPosition(0.5, 0.22);  // below the organ's middle, clear of the HUD
  v.message->VisibilityOff();
  v.renderer->AddViewProp(v.message);
  v.card->GetTextProperty()->SetFontFamilyToCourier();
  v.card->GetTextProperty()->SetFontSize(fontSize + 2);
  v.card->GetTextProperty()->SetColor(0.97, 0.97, 0.97);
  v.card->GetTextProperty()->SetJustificationToCentered();
  v.card->GetTextProperty()->SetVerticalJustificationToCentered();
  v.card->GetTextProperty()->SetBackgroundColor(0.06, 0.08, 0.12);
  v.card->GetTextProperty()->SetBackgroundOpacity(0.92);
  v.card->GetTextProperty()->SetFrame(1);
  v.card->GetTextProperty()->SetFrameColor(0.95, 0.8, 0.3);
  v.card->GetTextProperty()->SetFrameWidth(2);
  v.card->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  v.card->SetPosition(0.5, 0.5);
  v.card->VisibilityOff();
  v.overlay->AddViewProp(v.card);

  v.hud->GetTextProperty()->SetFontFamilyToCourier();
  v.hud->GetTextProperty()->SetFontSize(fontSize);
  v.hud->GetTextProperty()->SetColor(0.95, 0.95, 0.95);
  v.hud->GetTextProperty()->SetVerticalJustificationToTop();
  v.hud->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  v.hud->SetPosition(0.01, 0.98);
  v.renderer->AddViewProp(v.hud);

  switch (m_stereo) {
    case StereoMode::Off:
      break;
    case StereoMode::CrystalEyes:
      if (options.offscreen) {
        m_stereo = StereoMode::Anaglyph;
        m_notice =
            "quad-buffer stereo needs a window on a stereo display: offscreen images "
            "use anaglyph";
      } else if (displayOffersStereo()) {
        v.window->StereoCapableWindowOn();
      } else {
        m_stereo = StereoMode::Anaglyph;
        {
          m_notice =
              "the display offers no quad-buffer stereo visual: falling back to anaglyph "
              "(red left, cyan right)";
        }
      }
      break;
    default:
      break;
  }
  switch (m_stereo) {
    case StereoMode::Off:
      break;
    case StereoMode::CrystalEyes:
      v.window->SetStereoTypeToCrystalEyes();
      break;
    case StereoMode::Anaglyph:
      v.window->SetStereoTypeToAnaglyph();
      v.window->SetAnaglyphColorMask(4, 3);  // red to the left eye, green and blue to the right
      break;
    case StereoMode::Interlaced:
      v.window->SetStereoTypeToInterlaced();
      break;
    case StereoMode::SideBySide:
      v.window->SetStereoTypeToSplitViewportHorizontal();
      break;
  }
  v.window->SetStereoRender(m_stereo != StereoMode::Off ? 1 : 0);
}

OrganView::~OrganView() = default;

void OrganView::setSurface(const core::TriangleMesh& topology, const Eigen::Matrix3Xd& positions,
                           const Eigen::Matrix3Xd& normals) {
  Impl& v = *m_impl;
  vtkNew<vtkCellArray> polys;
  const Eigen::Matrix3Xi& t = topology.triangles();
  for (Eigen::Index k = 0; k < t.cols(); ++k) {
    const vtkIdType ids[3] = {t(0, k), t(1, k), t(2, k)};
    polys->InsertNextCell(3, ids);
  }
  v.surface->SetPolys(polys);
  // The flesh's mottling, fixed to the tissue where it lies now, so that it moves with it.
  v.flesh.resize(3, positions.cols());
  for (Eigen::Index i = 0; i < positions.cols(); ++i)
    v.flesh.col(i) = fleshColour(positions.col(i));
  v.rest = topology.positions();
  colourSurface();
  if (v.restMin == v.restMax) {
    v.restMin = positions.rowwise().minCoeff();
    v.restMax = positions.rowwise().maxCoeff();
  }
  moveSurface(positions, normals);
}

void OrganView::setBruises(std::span<const Bruise> bruises) {
  Impl& v = *m_impl;
  if (std::equal(bruises.begin(), bruises.end(), v.bruises.begin(), v.bruises.end())) return;
  v.bruises.assign(bruises.begin(), bruises.end());
  colourSurface();
}

void OrganView::colourSurface() {
  Impl& v = *m_impl;
  // Each bruise's spread on this mesh: at least twice the distance from its centre to the
  // nearest vertex, so that a bruise between the coarse vertices of the organ at rest still
  // colours the nearest (to 56% of its strength) rather than vanishing.
  std::vector<double> radii;
  for (const Bruise& b : v.bruises) {
    double nearest = std::numeric_limits<double>::infinity();
    for (Eigen::Index i = 0; i < v.rest.cols(); ++i) {
      nearest = std::min(nearest, (v.rest.col(i) - b.at_mm).norm());
    }
    radii.push_back(std::max(b.radius_mm, 2.0 * nearest));
  }
  v.colours->SetNumberOfComponents(3);
  v.colours->SetName("Colors");
  v.colours->SetNumberOfTuples(v.flesh.cols());
  for (Eigen::Index i = 0; i < v.flesh.cols(); ++i) {
    const Eigen::Vector3d c = v.bruises.empty()
                                  ? Eigen::Vector3d(v.flesh.col(i))
                                  : bruisedColour(v.flesh.col(i), v.rest.col(i), v.bruises, radii);
    v.colours->SetTuple3(i, 255.0 * c.x(), 255.0 * c.y(), 255.0 * c.z());
  }
  v.colours->Modified();
  v.surface->GetPointData()->SetScalars(v.colours);
  v.surface->Modified();
}

void OrganView::moveSurface(const Eigen::Matrix3Xd& positions, const Eigen::Matrix3Xd& normals) {
  Impl& v = *m_impl;
  setPoints(v.surfacePoints, positions, static_cast<int>(positions.cols()));
  setNormals(v.surfaceNormals, normals);
  v.surface->Modified();
}

void OrganView::setLattice(const LatticeOverlay* overlay) {
  Impl& v = *m_impl;
  v.haveLattice = overlay != nullptr;
  if (overlay != nullptr) {
    vtkNew<vtkCellArray> lines;
    for (const std::array<int, 2>& e : overlay->edges) {
      const vtkIdType ids[2] = {e[0], e[1]};
      lines->InsertNextCell(2, ids);
    }
    v.lattice->SetLines(lines);
    v.fixedIds = overlay->fixedNodes;
    v.operationNode = overlay->operationNode;
    v.fixedSphere->SetRadius(0.09 * overlay->cellSize_mm);
    v.operationSphere->SetRadius(0.14 * overlay->cellSize_mm);
  }
  showLattice(m_latticeShown);
}

void OrganView::moveLattice(const Eigen::Matrix3Xd& nodes, int count) {
  Impl& v = *m_impl;
  setPoints(v.latticePoints, nodes, count);
  v.lattice->Modified();
  v.fixedPoints->SetNumberOfPoints(static_cast<vtkIdType>(v.fixedIds.size()));
  for (std::size_t k = 0; k < v.fixedIds.size(); ++k) {
    const int n = v.fixedIds[k];
    if (n < count) v.fixedPoints->SetPoint(k, nodes(0, n), nodes(1, n), nodes(2, n));
  }
  v.fixedPoints->Modified();
  v.fixedNodes->Modified();
  if (v.operationNode >= 0 && v.operationNode < count) {
    const Eigen::Vector3d p = nodes.col(v.operationNode);
    v.operationSphere->SetCenter(p.x(), p.y(), p.z());
  }
}

void OrganView::showLattice(bool shown) {
  m_latticeShown = shown;
  Impl& v = *m_impl;
  const int visible = shown && v.haveLattice ? 1 : 0;
  v.latticeEdges->SetVisibility(visible);
  v.fixedActor->SetVisibility(visible);
  v.operationActor->SetVisibility(visible && v.operationNode >= 0 ? 1 : 0);
}

void OrganView::setTool(const core::Pose& tip, bool closed, const ToolCues* cues, int hand) {
  Impl::Tool& v = m_impl->tools[std::clamp(hand, 0, kMaxToolHands - 1)];
  setMatrix(v.toolMatrix, tip.orientation.normalized().toRotationMatrix(), tip.position);
  v.tip->SetVisibility(1);
  v.shaft->SetVisibility(1);
  const bool inReach = cues != nullptr && cues->inReach;
  if (closed) {
    v.tip->GetProperty()->SetColor(1.0, 0.7, 0.15);
  } else if (inReach) {
    v.tip->GetProperty()->SetColor(0.3, 1.0, 0.4);
  } else {
    v.tip->GetProperty()->SetColor(0.55, 0.75, 1.0);
  }
  const bool shadow = cues != nullptr && cues->shadow && tip.position.allFinite();
  v.shadow->SetVisibility(shadow ? 1 : 0);
  v.penumbra->SetVisibility(shadow ? 1 : 0);
  if (!shadow) return;
  const double height = std::max(0.0, tip.position.z() - cues->shadowPoint.z());
  const double radius = kTipRadius_mm + kShadowSpread * height;
  const double fade = std::min(1.0, height / kShadowFade_mm);
  // The disc source lies in z = 0: turn z onto the surface normal.
  const Eigen::Vector3d z = cues->shadowNormal.normalized();
  const Eigen::Vector3d helper =
      std::abs(z.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = z.cross(helper).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  // Lifted off the surface, the core above the penumbra, so that neither fights its depth.
  setMatrix(v.shadowMatrix, radius * r, cues->shadowPoint + 0.5 * z);
  setMatrix(v.penumbraMatrix, 1.6 * radius * r, cues->shadowPoint + 0.3 * z);
  const double core = 0.3 + 0.35 * fade, edge = 0.62 + 0.2 * fade;  // of the flesh's colour
  v.shadow->GetProperty()->SetColor(core * kFlesh[0], core * kFlesh[1], core * kFlesh[2]);
  v.penumbra->GetProperty()->SetColor(edge * kFlesh[0], edge * kFlesh[1], edge * kFlesh[2]);
}

void OrganView::setTask(const TaskMarker* task) {
  m_impl->task->set(task);
}

void OrganView::setTaskProgress(double progress) {
  m_impl->task->setProgress(progress);
}

void OrganView::setMessage(const std::string& message) {
  Impl& v = *m_impl;
  v.message->SetVisibility(message.empty() ? 0 : 1);
  v.message->SetInput(message.empty() ? " " : message.c_str());
}

void OrganView::setSupport(double z_mm) {
  Impl& v = *m_impl;
  const bool shown = std::isfinite(z_mm) && v.restMin != v.restMax;
  v.tray->SetVisibility(shown ? 1 : 0);
  if (!shown) return;
  // A fifth wider than the organ each way.
  const Eigen::Vector3d centre = 0.5 * (v.restMin + v.restMax);
  const Eigen::Vector3d half = 0.6 * (v.restMax - v.restMin);
  const double x0 = centre.x() - half.x(), x1 = centre.x() + half.x();
  const double y0 = centre.y() - half.y(), y1 = centre.y() + half.y();
  v.trayPoints->SetPoint(0, x0, y0, z_mm);
  v.trayPoints->SetPoint(1, x1, y0, z_mm);
  v.trayPoints->SetPoint(2, x1, y1, z_mm);
  v.trayPoints->SetPoint(3, x0, y1, z_mm);
  v.trayPoints->Modified();
}

void OrganView::setScoreCard(const std::string& text) {
  Impl& v = *m_impl;
  v.card->SetVisibility(text.empty() ? 0 : 1);
  v.card->SetInput(text.empty() ? " " : text.c_str());
  // The widest line fits the view: a fixed-width glyph is about 0.6 of the font size wide.
  std::size_t widest = 1, length = 0;
  for (const char c : text) {
    length = c == '\n' ? 0 : length + 1;
    widest = std::max(widest, length);
  }
  const double fits = 0.95 * m_options.width / (0.6 * static_cast<double>(widest));
  const int base = std::max(12, m_options.height / 56) + 2;
  v.card->GetTextProperty()->SetFontSize(std::max(6, std::min(base, static_cast<int>(fits))));
}

std::vector<Eigen::Vector3d> OrganView::toolTips() const {
  std::vector<Eigen::Vector3d> tips;
  for (const Impl::Tool& t : m_impl->tools) {
    if (t.tip->GetVisibility() == 0 || t.shaft->GetVisibility() == 0) continue;
    // Where the actors are drawn: their matrix's translation.
    const vtkMatrix4x4* m = t.toolMatrix;
    tips.emplace_back(m->GetElement(0, 3), m->GetElement(1, 3), m->GetElement(2, 3));
  }
  return tips;
}

void OrganView::setForce(const Eigen::Vector3d& at_mm, const Eigen::Vector3d& force_mN, int hand) {
  Impl::Tool& v = m_impl->tools[std::clamp(hand, 0, kMaxToolHands - 1)];
  const double length_mm = kArrow_mmPerN * 1e-3 * force_mN.norm();
  if (!(length_mm > 0.1) || !at_mm.allFinite()) {
    v.arrow->VisibilityOff();
    return;
  }
  // The arrow source points along +x with unit length: turn x onto the force, scale it.
  const Eigen::Vector3d x = force_mN.normalized();
  const Eigen::Vector3d helper =
      std::abs(x.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = helper.cross(x).normalized();
  const Eigen::Vector3d z = x.cross(y);
  Eigen::Matrix3d r;
  r.col(0) = length_mm * x;
  r.col(1) = length_mm * y;
  r.col(2) = length_mm * z;
  setMatrix(v.arrowMatrix, r, at_mm);
  v.arrow->VisibilityOn();
}

void OrganView::setHud(const HudState& hud) {
  HudState shown = hud;
  if (shown.notice.empty()) shown.notice = m_notice;
  m_impl->hud->SetInput(hudText(shown).c_str());
  // With two hands the bar shows the harder-pressed one: either may pass the safe force.
  double force_N = std::isfinite(hud.tissueForce_N) ? hud.tissueForce_N : hud.force_N;
  if (std::isfinite(hud.right.force_N)) {
    force_N = std::max(force_N, std::isfinite(hud.right.tissueForce_N) ? hud.right.tissueForce_N
                                                                       : hud.right.force_N);
  }
  m_impl->forceBar->set(force_N, hud.safeForce_N);
}

void OrganView::fitCamera() {
  Impl& v = *m_impl;
  const Eigen::Vector3d centre = 0.5 * (v.restMin + v.restMax);
  const double radius = std::max(1.0, 0.5 * (v.restMax - v.restMin).norm());
  const Eigen::Vector3d direction = Eigen::Vector3d(0.55, -1.0, 0.45).normalized();
  vtkCamera* camera = v.renderer->GetActiveCamera();
  camera->SetFocalPoint(centre.x(), centre.y(), centre.z());
  const Eigen::Vector3d eye = centre + 2.9 * radius * direction;
  camera->SetPosition(eye.x(), eye.y(), eye.z());
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->OrthogonalizeViewUp();
  camera->SetViewAngle(30.0);
  camera->SetEyeAngle(2.0);
  v.renderer->ResetCameraClippingRange();
  camera->SetClippingRange(0.2 * radius, 6.0 * radius);
}

void OrganView::render() {
  m_impl->window->Render();
}

void OrganView::saveImage(const std::string& pngPath) {
  writeWindowPng(m_impl->window, pngPath);
}

vtkRenderWindow* OrganView::window() noexcept {
  return m_impl->window;
}

vtkRenderer* OrganView::renderer() noexcept {
  return m_impl->renderer;
}

}  // namespace palpa::ui
