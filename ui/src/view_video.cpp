#include "palpa/ui/view_video.h"

#include "video_writer.h"

namespace palpa::ui {

ViewVideo::ViewVideo(OrganView& view, const std::string& path, int fps)
    : m_writer(std::make_unique<VideoWriter>(view.window(), path, fps)) {}

ViewVideo::~ViewVideo() = default;

void ViewVideo::addFrame() {
  m_writer->addFrame();
}

void ViewVideo::finish() {
  m_writer->finish();
}

int ViewVideo::frames() const noexcept {
  return m_writer->frames();
}

}  // namespace palpa::ui
