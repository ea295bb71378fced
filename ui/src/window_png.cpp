#include "window_png.h"

#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkRenderWindow.h>
#include <vtkWindowToImageFilter.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "palpa/core/load_error.h"

namespace palpa::ui {

void checkWritable(const std::string& path) {
  std::FILE* probe = std::fopen(path.c_str(), "wb");
  if (probe == nullptr) throw LoadError(path, 0, std::strerror(errno));
  std::fclose(probe);
}

void writeWindowPng(vtkRenderWindow* window, const std::string& pngPath) {
  checkWritable(pngPath);
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkNew<vtkPNGWriter> writer;
  writer->SetFileName(pngPath.c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  if (writer->GetErrorCode() != 0) throw LoadError(pngPath, 0, "could not write the PNG image");
}

}  // namespace palpa::ui
