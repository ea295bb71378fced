#include "palpa/organs/procedural_organs.h"

#include <vtkCellArray.h>
#include <vtkCleanPolyData.h>
#include <vtkDoubleArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>
#include <vtkWindowedSincPolyDataFilter.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace palpa::organs {
namespace {

// Sizes: adult organs after Gray's Anatomy / standard ultrasound sizes. Liver about 200 mm
// across (x), 150 mm cranio-caudal (y) and 90-110 mm thick at the right lobe (z), 1.2-2.0 l;
// kidney 110 x 60 x 35 mm; gallbladder about 90 mm long, 35 mm across at the fundus and
// 12 mm at the neck; stomach a J about 250 mm tall. Axes: x from the patient's right to left,
// y caudal to cranial, z posterior to anterior (so +z is the surface a surgeon faces).

// Polynomial smooth minimum (Quilez): min(a, b) where |a - b| >= k, and at most k/4 [mm]
// below it in the blend, so a union grows by at most about k/4.
double smoothMin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

// The same for intersections (cuts and subtractions): never below max(a, b), so it only
// removes material.
double smoothMax(double a, double b, double k) {
  return -smoothMin(-a, -b, k);
}

double signOf(double v) {
  return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

// An ellipsoid's distance, approximated as k0 (k0 - 1) / k1 (Quilez): its zero set is the
// exact ellipsoid and its gradient is about 1 near the surface, which is what the
// smooth blends and the marching cubes interpolation need.
struct Ellipsoid {
  Eigen::Vector3d centre;
  Eigen::Vector3d radii;  // semi-axes [mm]

  double value(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = p - centre;
    const double k0 = q.cwiseQuotient(radii).norm();
    const double k1 = q.cwiseQuotient(radii.cwiseProduct(radii)).norm();
    if (k1 <= 0.0) return -radii.minCoeff();  // the centre, where the ratio is 0/0
    return k0 * (k0 - 1.0) / k1;
  }
  Eigen::AlignedBox3d box() const { return {centre - radii, centre + radii}; }
};

// The exact distance to a round cone (Quilez): the hull of a sphere of radius ra at a and
// one of radius rb at b. Needs |ra - rb| < |b - a|.
struct RoundCone {
  Eigen::Vector3d a;
  Eigen::Vector3d b;
  double ra;  // [mm]
  double rb;  // [mm]

  double value(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d ba = b - a;
    const double l2 = ba.squaredNorm();
    const double rr = ra - rb;
    const double a2 = l2 - rr * rr;
    const double il2 = 1.0 / l2;
    const Eigen::Vector3d pa = p - a;
    const double y = pa.dot(ba);
    const double z = y - l2;
    const Eigen::Vector3d side = pa * l2 - ba * y;
    const double x2 = side.squaredNorm();
    const double y2 = y * y * l2;
    const double z2 = z * z * l2;
    const double k = signOf(rr) * rr * rr * x2;
    if (signOf(z) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - rb;  // the b cap
    if (signOf(y) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - ra;  // the a cap
    return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;              // the cone
  }
  Eigen::AlignedBox3d box() const {
    Eigen::AlignedBox3d out(a - Eigen::Vector3d::Constant(ra), a + Eigen::Vector3d::Constant(ra));
    out.extend(
        Eigen::AlignedBox3d(b - Eigen::Vector3d::Constant(rb), b + Eigen::Vector3d::Constant(rb)));
    return out;
  }
};

// A shape as an implicit function: negative inside, about the distance to the surface near
// it [mm]. `bounds` holds the zero level set; the sampling checks that it does.
struct ImplicitShape {
  std::function<double(const Eigen::Vector3d&)> value;
  Eigen::AlignedBox3d bounds;
};

// Liver: a large right lobe (-x) and a smaller left lobe tapering to the left (+x) in two
// ellipsoids, blended into one; the inferior (visceral) face flattened by a plane that faces
// down and slightly back, the superior face the right lobe's dome. The landmarks a surgeon
// finds it by (Gray's Anatomy): between the lobes, the falciform ligament's line over the
// anterior face (+z, the surgeon's side) and the umbilical notch it ends in at the inferior
// border (-y); on the underside (-z), the gallbladder fossa under the right lobe near that
// border, and the caudate lobe standing out behind it, cranially (+y). Each stays inside the
// lobes' box, so the organ keeps its size and its centre, and the right lobe's dome (where the
// scenarios grasp) is untouched.
ImplicitShape liverShape() {
  static const Ellipsoid rightLobe{{-32.0, 0.0, 0.0}, {70.0, 80.0, 52.0}};
  static const Ellipsoid leftLobe{{30.0, 18.0, 8.0}, {48.0, 44.0, 34.0}};
  static const Ellipsoid leftTip{{70.0, 28.0, 8.0}, {36.0, 24.0, 14.0}};
  static const Ellipsoid caudateLobe{{0.0, 40.0, -36.0}, {20.0, 17.0, 12.0}};
  static const Ellipsoid umbilicalNotch{{8.0, -54.0, 36.0}, {9.0, 16.0, 15.0}};
  static const Ellipsoid falciformGroove{{8.0, -6.0, 50.0}, {5.0, 66.0, 12.0}};
  static const Ellipsoid gallbladderFossa{{-12.0, -36.0, -47.0}, {16.0, 36.0, 15.0}};
  // Unit normal pointing out of the kept part (down and back), and the plane's offset [mm].
  static const Eigen::Vector3d visceralNormal = Eigen::Vector3d(0.0, -1.0, -0.35).normalized();
  constexpr double visceralOffset = 62.0;
  constexpr double lobeBlend = 30.0;     // [mm], the width of the saddle between the lobes
  constexpr double tipBlend = 20.0;      // [mm]
  constexpr double cutBlend = 12.0;      // [mm], rounds the inferior border
  constexpr double caudateBlend = 10.0;  // [mm]
  constexpr double notchBlend = 6.0;     // [mm], rounds the notch's and the fossa's lips
  constexpr double grooveBlend = 4.0;    // [mm]
  ImplicitShape shape;
  shape.value = [](const Eigen::Vector3d& p) {
    double d = smoothMin(rightLobe.value(p), leftLobe.value(p), lobeBlend);
    d = smoothMin(d, leftTip.value(p), tipBlend);
    d = smoothMax(d, p.dot(visceralNormal) - visceralOffset, cutBlend);
    d = smoothMin(d, caudateLobe.value(p), caudateBlend);
    d = smoothMax(d, -umbilicalNotch.value(p), notchBlend);
    d = smoothMax(d, -gallbladderFossa.value(p), notchBlend);
    return smoothMax(d, -falciformGroove.value(p), grooveBlend);
  };
  shape.bounds = rightLobe.box().extend(leftLobe.box()).extend(leftTip.box());
  // A blend lowers the value by at most k/4, so the union grows by about that; k/2 leaves
  // room for the approximate ellipsoid distance.
  shape.bounds.min().array() -= 0.5 * lobeBlend;
  shape.bounds.max().array() += 0.5 * lobeBlend;
  return shape;
}

// Kidney: an ellipsoid with its long axis cranio-caudal (y) and the hilum cut into the
// medial side (+x) by a smooth subtraction of a smaller ellipsoid that reaches through the
// whole thickness, so the bean stays one genus-0 piece with a concave medial border.
ImplicitShape kidneyShape() {
  static const Ellipsoid body{{0.0, 0.0, 0.0}, {31.0, 56.0, 18.0}};
  static const Ellipsoid hilum{{38.0, 0.0, 0.0}, {16.0, 22.0, 30.0}};
  constexpr double hilumBlend = 10.0;  // [mm], rounds the hilum's lips
  ImplicitShape shape;
  shape.value = [](const Eigen::Vector3d& p) {
    return smoothMax(body.value(p), -hilum.value(p), hilumBlend);
  };
  shape.bounds = body.box();
  return shape;
}

// A node of a tube's centreline: its position and the tube's radius there [mm].
struct TubeNode {
  Eigen::Vector3d position;
  double radius;
};

// A tube of varying radius along a smooth centreline: a Catmull-Rom spline through the nodes
// (position and radius alike), sampled into short round cones that share their end spheres,
// so the tube has no seams; a small blend smooths the creases on the inside of bends.
ImplicitShape tubeShape(const std::vector<TubeNode>& nodes, double blend) {
  constexpr int samplesPerSpan = 6;  // spans of 40 mm give 7 mm cones, far below the radius
  const int last = static_cast<int>(nodes.size()) - 1;
  // The end tangents come from mirrored phantom nodes.
  const auto node = [&nodes, last](int i) -> Eigen::Vector4d {
    const auto at = [&nodes](int k) {
      return Eigen::Vector4d(nodes[k].position.x(), nodes[k].position.y(), nodes[k].position.z(),
                             nodes[k].radius);
    };
    if (i < 0) return 2.0 * at(0) - at(1);
    if (i > last) return 2.0 * at(last) - at(last - 1);
    return at(i);
  };
  std::vector<Eigen::Vector4d> samples;
  for (int i = 0; i < last; ++i) {
    const Eigen::Vector4d p0 = node(i - 1);
    const Eigen::Vector4d p1 = node(i);
    const Eigen::Vector4d p2 = node(i + 1);
    const Eigen::Vector4d p3 = node(i + 2);
    for (int j = 0; j < samplesPerSpan; ++j) {
      const double t = static_cast<double>(j) / samplesPerSpan;
      const double t2 = t * t;
      const double t3 = t2 * t;
      samples.push_back(0.5 *
                        (2.0 * p1 + (p2 - p0) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2 +
                         (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3));
    }
  }
  samples.push_back(node(last));
  std::vector<RoundCone> cones;
  for (size_t i = 0; i + 1 < samples.size(); ++i) {
    cones.push_back(
        {samples[i].head<3>(), samples[i + 1].head<3>(), samples[i][3], samples[i + 1][3]});
  }
  // Per cone a bounding sphere, so that a sample skips the cones too far away to matter.
  std::vector<Eigen::Vector4d> spheres;
  for (const RoundCone& cone : cones) {
    const Eigen::Vector3d centre = 0.5 * (cone.a + cone.b);
    const double radius = 0.5 * (cone.b - cone.a).norm() + std::max(cone.ra, cone.rb);
    spheres.emplace_back(centre.x(), centre.y(), centre.z(), radius);
  }
  ImplicitShape shape;
  shape.bounds = cones.front().box();
  for (const RoundCone& cone : cones) shape.bounds.extend(cone.box());
  shape.bounds.min().array() -= 0.5 * blend;  // the blends' growth, about k/4 (see liver)
  shape.bounds.max().array() += 0.5 * blend;
  shape.value = [cones, spheres, blend](const Eigen::Vector3d& p) {
    double d = cones.front().value(p);
    for (size_t i = 1; i < cones.size(); ++i) {
      // A cone at least `blend` beyond the current value leaves the smooth minimum as it is,
      // and the distance to its bounding sphere is below its own: skipping it is exact.
      if ((p - spheres[i].head<3>()).norm() - spheres[i][3] >= d + blend) continue;
      d = smoothMin(d, cones[i].value(p), blend);
    }
    return d;
  };
  return shape;
}

// Gallbladder: a pear-shaped sac, 90 mm from the fundus (-x, 35 mm across) to the neck (+x,
// 12 mm across), along a centreline that bows 5 mm upward (+y), with Hartmann's pouch, the
// bulge of the infundibulum below the neck (-y) that a surgeon grasps to retract it.
ImplicitShape gallbladderShape() {
  constexpr double fundusRadius = 17.5;                         // [mm]
  constexpr double neckRadius = 6.0;                            // [mm]
  constexpr double length = 90.0;                               // [mm], outside to outside
  constexpr double chord = length - fundusRadius - neckRadius;  // between the end centres
  constexpr double sagitta = 5.0;                               // [mm]
  // The radius profile from the fundus (s = 0) to the neck (s = 1): the body keeps most of
  // the fundus's width, then it narrows to the neck (the infundibulum).
  constexpr std::array<std::pair<double, double>, 6> profile{
      {{0.0, fundusRadius}, {0.2, 16.5}, {0.4, 14.0}, {0.6, 11.0}, {0.8, 8.0}, {1.0, neckRadius}}};
  std::vector<TubeNode> nodes;
  for (const auto& [s, radius] : profile) {
    const double x = (s - 0.5) * chord;
    const double y = sagitta * (1.0 - 4.0 * (s - 0.5) * (s - 0.5));  // a parabolic bow
    nodes.push_back({Eigen::Vector3d(x, y, 0.0), radius});
  }
  static const Ellipsoid hartmannsPouch{{20.0, -3.0, 0.0}, {10.0, 8.5, 8.0}};
  constexpr double pouchBlend = 5.0;  // [mm]
  ImplicitShape sac = tubeShape(nodes, 2.0);
  ImplicitShape shape;
  shape.value = [tube = sac.value](const Eigen::Vector3d& p) {
    return smoothMin(tube(p), hartmannsPouch.value(p), pouchBlend);
  };
  shape.bounds = sac.bounds.extend(hartmannsPouch.box());
  return shape;
}

// Stomach: a solid J in the frontal (x-y) plane. The fundus and body descend on the left (the
// greater curvature's side), the lower body turns right into the antrum, which rises to the
// pylorus; the lumen is not modelled. The tube narrows from 62 mm at the fundus and body to
// 24 mm before the pylorus, whose sphincter is a waist of 16 mm before the duodenal bulb; the
// lesser curvature (the J's inside) is notched at the angular incisure, where the body turns
// into the antrum.
ImplicitShape stomachShape() {
  const std::vector<TubeNode> nodes{
      {{-10.0, 118.0, 0.0}, 30.0},  // fundus
      {{-17.0, 78.0, 0.0}, 31.0},   //
      {{-19.0, 34.0, 0.0}, 30.0},   // body
      {{-16.0, -12.0, 0.0}, 28.0},  //
      {{-8.0, -50.0, 0.0}, 24.0},   // lower body, the angular incisure opposite
      {{8.0, -78.0, 0.0}, 20.0},    // antrum, the J's bottom
      {{28.0, -82.0, 0.0}, 15.0},   //
      {{39.0, -64.0, 0.0}, 12.0},   //
      {{41.0, -46.0, 0.0}, 8.0},    // pylorus
      {{41.0, -36.0, 0.0}, 11.0},   // the duodenal bulb's start
  };
  static const Ellipsoid incisure{{22.0, -46.0, 0.0}, {9.0, 9.0, 40.0}};
  constexpr double incisureBlend = 6.0;  // [mm]
  ImplicitShape tube = tubeShape(nodes, 2.0);
  ImplicitShape shape;
  shape.value = [body = tube.value](const Eigen::Vector3d& p) {
    return smoothMax(body(p), -incisure.value(p), incisureBlend);
  };
  shape.bounds = tube.bounds;
  return shape;
}

struct Entry {
  OrganShapeInfo info;
  ImplicitShape (*make)();
};

// The voxel sizes give about 3,000-12,000 triangles each (the tests check the count).
const std::array<Entry, 4>& catalog() {
  static const std::array<Entry, 4> entries{{
      {{"liver",
        "liver: right and tapering left lobe, falciform line and notch, gallbladder fossa, "
        "caudate lobe",
        4.5},
       &liverShape},
      {{"kidney", "kidney: a 110 mm bean with the hilum on the medial side", 2.0}, &kidneyShape},
      {{"gallbladder",
        "gallbladder: a 90 mm pear-shaped sac tapering to the neck, Hartmann's pouch", 1.5},
       &gallbladderShape},
      {{"stomach", "stomach: a solid 250 mm J, fundus to pylorus, angular incisure", 3.75},
       &stomachShape},
  }};
  return entries;
}

// Samples the shape on a grid of `voxel` [mm] that reaches at least 2 voxels past its
// bounds. Grid nodes sit at integer multiples of the voxel, so the same voxel always gives
// the same samples.
vtkSmartPointer<vtkImageData> sampleGrid(const ImplicitShape& shape, double voxel) {
  constexpr double padVoxels = 3.0;  // >= 2 voxels of outside all around, for the extractor
  Eigen::Vector3i lo;
  Eigen::Vector3i dims;
  for (int k = 0; k < 3; ++k) {
    lo[k] = static_cast<int>(std::floor(shape.bounds.min()[k] / voxel - padVoxels));
    const int hi = static_cast<int>(std::ceil(shape.bounds.max()[k] / voxel + padVoxels));
    dims[k] = hi - lo[k] + 1;
  }
  vtkSmartPointer<vtkImageData> grid = vtkSmartPointer<vtkImageData>::New();
  grid->SetDimensions(dims.x(), dims.y(), dims.z());
  grid->SetSpacing(voxel, voxel, voxel);
  grid->SetOrigin(lo.x() * voxel, lo.y() * voxel, lo.z() * voxel);
  vtkNew<vtkDoubleArray> values;
  values->SetName("implicit");
  values->SetNumberOfTuples(static_cast<vtkIdType>(dims.x()) * dims.y() * dims.z());
  // A sample at (nearly) exactly 0 would put several edge crossings on one grid node, which
  // the float points of the extractor cannot tell apart: zero-area triangles and pinched
  // vertices. Moving such samples off 0 by 1e-4 voxel shifts the surface by as much, which
  // nothing downstream can see.
  const double minMagnitude = 1e-4 * voxel;
  vtkIdType index = 0;
  for (int k = 0; k < dims.z(); ++k) {
    for (int j = 0; j < dims.y(); ++j) {
      for (int i = 0; i < dims.x(); ++i, ++index) {
        const Eigen::Vector3d p(lo.x() + i, lo.y() + j, lo.z() + k);
        double v = shape.value(p * voxel);
        if (std::abs(v) < minMagnitude) v = v < 0.0 ? -minMagnitude : minMagnitude;
        const bool onBorder = i == 0 || j == 0 || k == 0 || i == dims.x() - 1 ||
                              j == dims.y() - 1 || k == dims.z() - 1;
        if (onBorder && v <= 0.0) {
          throw std::logic_error("procedural organ: the shape reaches past its bounds");
        }
        values->SetValue(index, v);
      }
    }
  }
  grid->GetPointData()->SetScalars(values);
  return grid;
}

// Edge collapse of the triangles whose area is below `minArea` [mm^2], then removal of the
// triangles that repeat a vertex and of the vertices that no triangle uses.
core::TriangleMesh compact(Eigen::Matrix3Xd positions, std::vector<std::array<int, 3>> tris,
                           double minArea) {
  const int vertexCount = static_cast<int>(positions.cols());
  std::vector<int> parent(vertexCount);
  std::iota(parent.begin(), parent.end(), 0);
  const auto root = [&parent](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  // Collapsing can make a neighbour degenerate in turn, so repeat until nothing changes (a
  // few passes at most; marching cubes with smoothing rarely gives any).
  for (bool changed = true; changed;) {
    changed = false;
    for (std::array<int, 3>& t : tris) {
      for (int& v : t) v = root(v);
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
      const Eigen::Vector3d a = positions.col(t[0]);
      const Eigen::Vector3d b = positions.col(t[1]);
      const Eigen::Vector3d c = positions.col(t[2]);
      if (0.5 * (b - a).cross(c - a).norm() >= minArea) continue;
      // Merge the shortest edge's ends into the lower index (deterministic) at their midpoint.
      const std::array<double, 3> lengths{(b - a).squaredNorm(), (c - b).squaredNorm(),
                                          (a - c).squaredNorm()};
      const int e =
          static_cast<int>(std::min_element(lengths.begin(), lengths.end()) - lengths.begin());
      const int u = std::min(t[e], t[(e + 1) % 3]);
      const int w = std::max(t[e], t[(e + 1) % 3]);
      const Eigen::Vector3d mid = 0.5 * (positions.col(u) + positions.col(w));
      positions.col(u) = mid;
      parent[w] = u;
      changed = true;
    }
  }
  std::vector<int> newIndex(vertexCount, -1);
  std::vector<std::array<int, 3>> kept;
  kept.reserve(tris.size());
  for (std::array<int, 3> t : tris) {
    for (int& v : t) v = root(v);
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
    kept.push_back(t);
  }
  int used = 0;
  for (const std::array<int, 3>& t : kept) {
    for (const int v : t) {
      if (newIndex[v] < 0) newIndex[v] = used++;
    }
  }
  Eigen::Matrix3Xd outPositions(3, used);
  for (int v = 0; v < vertexCount; ++v) {
    if (newIndex[v] >= 0) outPositions.col(newIndex[v]) = positions.col(v);
  }
  Eigen::Matrix3Xi outTriangles(3, static_cast<Eigen::Index>(kept.size()));
  double sixVolume = 0.0;  // six times the signed volume [mm^3]
  for (size_t t = 0; t < kept.size(); ++t) {
    for (int c = 0; c < 3; ++c)
      outTriangles(c, static_cast<Eigen::Index>(t)) = newIndex[kept[t][c]];
    const Eigen::Vector3d a = outPositions.col(outTriangles(0, static_cast<Eigen::Index>(t)));
    const Eigen::Vector3d b = outPositions.col(outTriangles(1, static_cast<Eigen::Index>(t)));
    const Eigen::Vector3d c = outPositions.col(outTriangles(2, static_cast<Eigen::Index>(t)));
    sixVolume += a.dot(b.cross(c));
  }
  // The extractor's winding depends on the sign convention; the mesh wants CCW seen from
  // outside, i.e. a positive volume.
  if (sixVolume < 0.0) outTriangles.row(1).swap(outTriangles.row(2));
  // Centred on its bounding box, so each organ sits on the origin whatever its primitives.
  if (used > 0) {
    const Eigen::Vector3d centre =
        0.5 * (outPositions.rowwise().minCoeff() + outPositions.rowwise().maxCoeff());
    outPositions.colwise() -= centre;
  }
  return core::TriangleMesh(std::move(outPositions), std::move(outTriangles));
}

}  // namespace

const OrganShapeInfo* organShapes(int* count) {
  static const std::array<OrganShapeInfo, 4> infos = [] {
    std::array<OrganShapeInfo, 4> out{};
    for (size_t i = 0; i < out.size(); ++i) out[i] = catalog()[i].info;
    return out;
  }();
  if (count != nullptr) *count = static_cast<int>(infos.size());
  return infos.data();
}

core::TriangleMesh makeOrganShape(const std::string& name, double voxel_mm) {
  if (!(voxel_mm > 0.2 && voxel_mm <= 50.0)) {
    throw std::invalid_argument("organ shape: the voxel must be in (0.2, 50] mm, not " +
                                std::to_string(voxel_mm));
  }
  const Entry* entry = nullptr;
  for (const Entry& e : catalog()) {
    if (name == e.info.name) entry = &e;
  }
  if (entry == nullptr) {
    throw std::invalid_argument("unknown organ shape '" + name +
                                "' (known: liver, kidney, gallbladder, stomach)");
  }
  const ImplicitShape shape = entry->make();
  const vtkSmartPointer<vtkImageData> grid = sampleGrid(shape, voxel_mm);

  vtkNew<vtkFlyingEdges3D> extract;
  extract->SetInputData(grid);
  extract->SetValue(0, 0.0);
  extract->ComputeNormalsOff();
  extract->ComputeGradientsOff();
  extract->ComputeScalarsOff();
  extract->InterpolateAttributesOff();
  vtkNew<vtkTriangleFilter> triangulate;
  triangulate->SetInputConnection(extract->GetOutputPort());
  triangulate->PassVertsOff();
  triangulate->PassLinesOff();
  vtkNew<vtkCleanPolyData> merge;
  merge->SetInputConnection(triangulate->GetOutputPort());
  merge->PointMergingOn();
  merge->SetTolerance(0.0);
  // Light smoothing evens out the slivers that marching cubes leaves where the surface passes
  // near a grid node. Windowed sinc hardly shrinks (unlike Laplacian smoothing), and on a
  // closed mesh without feature edges it moves every vertex alike.
  vtkNew<vtkWindowedSincPolyDataFilter> smooth;
  smooth->SetInputConnection(merge->GetOutputPort());
  smooth->SetNumberOfIterations(15);
  smooth->SetPassBand(0.1);
  smooth->NormalizeCoordinatesOff();
  smooth->FeatureEdgeSmoothingOff();
  smooth->BoundarySmoothingOff();
  smooth->NonManifoldSmoothingOff();
  smooth->Update();

  vtkPolyData* poly = smooth->GetOutput();
  Eigen::Matrix3Xd positions(3, poly->GetNumberOfPoints());
  for (vtkIdType p = 0; p < poly->GetNumberOfPoints(); ++p) {
    double x[3];
    poly->GetPoint(p, x);
    for (int k = 0; k < 3; ++k) positions(k, p) = x[k];
  }
  std::vector<std::array<int, 3>> tris;
  vtkCellArray* polys = poly->GetPolys();
  tris.reserve(static_cast<size_t>(polys->GetNumberOfCells()));
  vtkNew<vtkIdList> ids;
  polys->InitTraversal();
  while (polys->GetNextCell(ids)) {
    if (ids->GetNumberOfIds() != 3) continue;
    tris.push_back({static_cast<int>(ids->GetId(0)), static_cast<int>(ids->GetId(1)),
                    static_cast<int>(ids->GetId(2))});
  }
  // Degenerate means below a millionth of a voxel's face (sides of a thousandth of a voxel):
  // far above the rounding of the extractor's float points, and far below the triangles that
  // marching cubes makes from samples at least 1e-4 voxel off the level once smoothed.
  return compact(std::move(positions), std::move(tris), 1e-6 * voxel_mm * voxel_mm);
}

}  // namespace palpa::organs
