#pragma once

#include <memory>
#include <string>

#include "palpa/ui/organ_view.h"

namespace palpa::ui {

class VideoWriter;

// An Ogg Theora video (.ogv) of a view, one frame per addFrame() of what the view shows.
class ViewVideo {
 public:
  // Throws LoadError naming `path` when it cannot be written.
  ViewVideo(OrganView& view, const std::string& path, int fps = 30);
  ~ViewVideo();
  ViewVideo(const ViewVideo&) = delete;
  ViewVideo& operator=(const ViewVideo&) = delete;
  void addFrame();
  void finish();
  int frames() const noexcept;

 private:
  std::unique_ptr<VideoWriter> m_writer;
};

}  // namespace palpa::ui
