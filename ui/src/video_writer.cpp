#include "video_writer.h"

#include "palpa/core/load_error.h"

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkOggTheoraWriter.h>
#include <vtkRenderWindow.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace palpa::ui {

struct VideoWriter::Impl {
  vtkRenderWindow* window = nullptr;
  vtkNew<vtkWindowToImageFilter> grab;
  // The frame handed to the writer: the grab cropped or padded to the video's size.
  vtkNew<vtkImageData> frame;
  vtkNew<vtkOggTheoraWriter> writer;
  int width = 0, height = 0;  // [px], even; 0 until the first frame
  bool started = false;       // Start() called: End() must follow

  // Copies the grabbed RGB image into `frame`, from the bottom-left corner (VTK's image
  // origin), cropping what does not fit and padding the rest with black.
  void copyGrab() {
    vtkImageData* image = grab->GetOutput();
    int dims[3];
    image->GetDimensions(dims);
    const int components = image->GetNumberOfScalarComponents();
    const auto* src = static_cast<const unsigned char*>(image->GetScalarPointer());
    auto* dst = static_cast<unsigned char*>(frame->GetScalarPointer());
    std::memset(dst, 0, static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
    const int rows = std::min(height, dims[1]);
    const int cols = std::min(width, dims[0]);
    for (int y = 0; y < rows; ++y) {
      const unsigned char* s = src + static_cast<std::size_t>(y) * dims[0] * components;
      unsigned char* d = dst + static_cast<std::size_t>(y) * width * 3;
      if (components == 3) {
        std::memcpy(d, s, static_cast<std::size_t>(cols) * 3);
      } else {
        for (int x = 0; x < cols; ++x) std::memcpy(d + 3 * x, s + components * x, 3);
      }
    }
    frame->Modified();
  }
};

VideoWriter::VideoWriter(vtkRenderWindow* window, const std::string& path, int fps)
    : m_impl(std::make_unique<Impl>()), m_path(path) {
  if (window == nullptr) throw std::invalid_argument("VideoWriter: no render window");
  if (fps < 1 || fps > 5000) {
    throw std::invalid_argument("VideoWriter: " + std::to_string(fps) +
                                " frames/s is outside 1..5000");
  }
  // vtkOggTheoraWriter opens the file only at the first frame and then just warns, writing
  // nothing; open it here so a bad path fails at once and names itself.
  std::FILE* probe = std::fopen(path.c_str(), "wb");
  if (probe == nullptr) {
    throw LoadError(path, 0, std::string("cannot open for writing: ") + std::strerror(errno));
  }
  std::fclose(probe);

  m_impl->window = window;
  m_impl->grab->SetInput(window);
  m_impl->grab->SetInputBufferTypeToRGB();
  // Read the back buffer of a fresh render (the filter renders with swapping off): the front
  // buffer of an offscreen or covered window holds nothing dependable.
  m_impl->grab->ReadFrontBufferOff();
  m_impl->grab->ShouldRerenderOn();
  m_impl->writer->SetInputData(m_impl->frame);
  m_impl->writer->SetFileName(path.c_str());
  m_impl->writer->SetRate(fps);
  m_impl->writer->SetQuality(2);
  m_impl->writer->SubsamplingOff();
}

VideoWriter::~VideoWriter() {
  try {
    finish();
  } catch (const std::exception&) {
    // Nothing to report it to from a destructor; finish() explicitly to see the error.
  }
}

void VideoWriter::addFrame() {
  if (m_finished) throw LoadError(m_path, 0, "frame added after the video was finished");
  Impl& impl = *m_impl;
  impl.grab->Modified();
  impl.grab->Update();
  if (impl.width == 0) {
    int dims[3];
    impl.grab->GetOutput()->GetDimensions(dims);
    impl.width = dims[0] & ~1;
    impl.height = dims[1] & ~1;
    if (impl.width < 2 || impl.height < 2) {
      throw LoadError(m_path, 0,
                      "the window is " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                          " pixels, too small for a video");
    }
    impl.frame->SetDimensions(impl.width, impl.height, 1);
    impl.frame->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  }
  impl.copyGrab();
  if (!impl.started) {
    impl.writer->Start();
    impl.started = true;
  }
  impl.writer->Write();
  if (impl.writer->GetError() != 0) {
    throw LoadError(m_path, 0,
                    std::string("video encoding failed: ") +
                        vtkGenericMovieWriter::GetStringFromErrorCode(impl.writer->GetErrorCode()));
  }
  ++m_frames;
}

void VideoWriter::finish() {
  if (m_finished) return;
  m_finished = true;
  if (!m_impl->started) return;  // the probe left an empty file; no stream was started
  m_impl->writer->End();
  if (m_impl->writer->GetError() != 0) {
    throw LoadError(
        m_path, 0,
        std::string("video could not be finished: ") +
            vtkGenericMovieWriter::GetStringFromErrorCode(m_impl->writer->GetErrorCode()));
  }
  // vtkOggTheoraWriter does not check its fwrite()s (a full disk goes unreported): at least
  // make sure the headers reached the file.
  std::error_code error;
  const auto bytes = std::filesystem::file_size(m_path, error);
  if (error || bytes == 0) throw LoadError(m_path, 0, "the video file is empty after writing");
}

}  // namespace palpa::ui
