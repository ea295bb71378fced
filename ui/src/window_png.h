#pragma once

#include <string>

class vtkRenderWindow;

namespace palpa::ui {

// Throws LoadError naming the path when the file cannot be created (before any rendering).
void checkWritable(const std::string& path);
// Renders `window` and writes its image as a PNG; throws LoadError naming the path on failure.
void writeWindowPng(vtkRenderWindow* window, const std::string& pngPath);

}  // namespace palpa::ui
