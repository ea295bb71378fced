#pragma once

#include <memory>
#include <string>

class vtkRenderWindow;

namespace palpa::ui {

// Ogg Theora video (.ogv) of a render window, a frame per addFrame(): the review window
// records the replay so a session can be watched without Palpa. The first frame fixes the
// video's size: the window's size rounded down to even pixels (Theora's 4:2:0 chroma planes
// and vtkOggTheoraWriter's colour conversion assume even dimensions); later frames of another
// size are cropped or padded with black to it, since a stream cannot change size midway.
class VideoWriter {
 public:
  // Starts writing `path` (.ogv) from `window`'s frames at `fps` [frames/s, 1..5000]. Throws
  // LoadError(path, ...) when the file cannot be opened and std::invalid_argument for a null
  // window or an fps outside that range. `window` must outlive the writer.
  VideoWriter(vtkRenderWindow* window, const std::string& path, int fps = 30);
  ~VideoWriter();  // finishes if not finished (errors then are swallowed: no throw here)
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Renders the window, grabs its image and encodes it. Throws LoadError if the writer
  // reported an error, or after finish().
  void addFrame();
  // Flushes and closes the file; throws LoadError if the writer reported an error. Further
  // calls do nothing.
  void finish();
  int frames() const noexcept { return m_frames; }

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  std::string m_path;
  int m_frames = 0;
  bool m_finished = false;
};

}  // namespace palpa::ui
