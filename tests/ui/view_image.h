#pragma once

// Reading rendered views back in the ui tests: images, blobs, and where a world point lands.
#include <gtest/gtest.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkWindowToImageFilter.h>

#include <Eigen/Core>
#include <cstdlib>
#include <vector>

#include "palpa/ui/organ_view.h"

namespace palpa::ui {

// An RGB image read back from the view: width x height, rows bottom up.
struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;
  // A pixel off the image fails the test and reads as -1.
  int at(int x, int y, int c) const {
    if (x < 0 || x >= width || y < 0 || y >= height) {
      ADD_FAILURE() << "pixel (" << x << ", " << y << ") is off the " << width << " x " << height
                    << " image";
      return -1;
    }
    return rgb[3 * (y * width + x) + c];
  }
};

inline Image grab(OrganView& view) {
  view.render();
  vtkNew<vtkWindowToImageFilter> filter;
  filter->SetInput(view.window());
  filter->ReadFrontBufferOff();
  filter->Update();
  vtkImageData* data = filter->GetOutput();
  Image image;
  int dims[3];
  data->GetDimensions(dims);
  image.width = dims[0];
  image.height = dims[1];
  const auto* p = static_cast<const unsigned char*>(data->GetScalarPointer());
  const int components = data->GetNumberOfScalarComponents();
  for (int i = 0; i < image.width * image.height; ++i) {
    for (int c = 0; c < 3; ++c) image.rgb.push_back(p[components * i + c]);
  }
  return image;
}

// Centroid of the pixels whose channel c differs from the background's by more than 12.
inline Eigen::Vector3d channelBlob(const Image& image, const Image& background, int c) {
  double sx = 0.0, sy = 0.0, n = 0.0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (std::abs(image.at(x, y, c) - background.at(x, y, c)) > 12) {
        sx += x;
        sy += y;
        n += 1.0;
      }
    }
  }
  return {n > 0 ? sx / n : 0.0, n > 0 ? sy / n : 0.0, n};
}

// The pixel (x right, y up, as Image rows) where world point p lands in the view's 3D renderer.
inline Eigen::Vector2d project(OrganView& view, const Eigen::Vector3d& p) {
  vtkRenderer* r = view.renderer();
  r->SetWorldPoint(p.x(), p.y(), p.z(), 1.0);
  r->WorldToDisplay();
  double d[3];
  r->GetDisplayPoint(d);
  return {d[0], d[1]};
}

}  // namespace palpa::ui
