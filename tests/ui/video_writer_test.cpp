#include "video_writer.h"

#include "palpa/core/load_error.h"

#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkActor.h>
#include <vtkNew.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace palpa::ui {
namespace {

// A fresh directory under the system's temporary one, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    m_path = std::filesystem::temp_directory_path() /
             ("palpa_video_writer_test_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(m_path);
    std::filesystem::create_directories(m_path);
  }
  ~TempDir() { std::filesystem::remove_all(m_path); }
  const std::filesystem::path& path() const { return m_path; }

 private:
  std::filesystem::path m_path;
};

// An offscreen window showing a sphere that move() shifts to the right, so every frame differs.
struct SphereScene {
  SphereScene(int width, int height) {
    sphere->SetRadius(0.3);
    sphere->SetThetaResolution(24);
    sphere->SetPhiResolution(24);
    mapper->SetInputConnection(sphere->GetOutputPort());
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(0.9, 0.4, 0.3);
    renderer->AddActor(actor);
    renderer->SetBackground(0.1, 0.15, 0.2);
    window->SetOffScreenRendering(1);
    window->SetSize(width, height);
    window->AddRenderer(renderer);
    renderer->ResetCamera(-1.5, 1.5, -1.0, 1.0, -1.0, 1.0);
  }
  void move(int frame) { sphere->SetCenter(-1.0 + 0.1 * frame, 0.2 * (frame % 3), 0.0); }

  vtkNew<vtkSphereSource> sphere;
  vtkNew<vtkPolyDataMapper> mapper;
  vtkNew<vtkActor> actor;
  vtkNew<vtkRenderer> renderer;
  vtkNew<vtkRenderWindow> window;
};

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void expectTheoraFile(const std::filesystem::path& path) {
  ASSERT_TRUE(std::filesystem::exists(path));
  const std::string bytes = readFile(path);
  EXPECT_GT(bytes.size(), 1024u);
  EXPECT_EQ(bytes.substr(0, 4), "OggS");
  EXPECT_NE(bytes.substr(0, 200).find("theora"), std::string::npos);
}

}  // namespace

TEST(VideoWriter, WritesTwentyFramesOfAMovingSphereAsOggTheora) {
  TempDir dir;
  const std::filesystem::path path = dir.path() / "sphere.ogv";
  SphereScene scene(320, 240);
  {
    VideoWriter video(scene.window, path.string(), 30);
    for (int i = 0; i < 20; ++i) {
      scene.move(i);
      video.addFrame();
    }
    EXPECT_EQ(video.frames(), 20);
    video.finish();
    EXPECT_EQ(video.frames(), 20);
    video.finish();  // a second finish does nothing
    EXPECT_THROW(video.addFrame(), LoadError);
  }
  expectTheoraFile(path);
}

TEST(VideoWriter, OddWindowSizesAreCroppedToEvenOnes) {
  TempDir dir;
  const std::filesystem::path path = dir.path() / "odd.ogv";
  SphereScene scene(321, 239);
  {
    VideoWriter video(scene.window, path.string(), 25);
    for (int i = 0; i < 10; ++i) {
      scene.move(i);
      video.addFrame();
    }
    // A window resized midway keeps the stream's size (cropped or padded), not an error.
    scene.window->SetSize(300, 260);
    for (int i = 10; i < 15; ++i) {
      scene.move(i);
      video.addFrame();
    }
    EXPECT_EQ(video.frames(), 15);
  }  // the destructor finishes
  expectTheoraFile(path);
  // The Theora identification header holds the picture size, 24-bit big-endian, at bytes
  // 14..16 (width) and 17..19 (height) of the packet, after the page header of 28 bytes.
  const std::string bytes = readFile(path);
  const std::size_t header = bytes.find("theora");
  ASSERT_NE(header, std::string::npos);
  ASSERT_GT(bytes.size(), header + 19);
  auto u24 = [&](std::size_t at) {
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data() + at);
    return (p[0] << 16) | (p[1] << 8) | p[2];
  };
  // "theora" starts one byte into the packet (after the 0x80 packet type).
  EXPECT_EQ(u24(header - 1 + 14), 320);
  EXPECT_EQ(u24(header - 1 + 17), 238);
}

TEST(VideoWriter, APathInAMissingDirectoryThrowsLoadErrorNamingIt) {
  TempDir dir;
  const std::string path = (dir.path() / "no" / "such" / "dir" / "video.ogv").string();
  SphereScene scene(320, 240);
  try {
    VideoWriter video(scene.window, path);
    FAIL() << "no throw";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(VideoWriter, AWriterWithoutFramesLeavesAnEmptyFile) {
  TempDir dir;
  const std::filesystem::path path = dir.path() / "empty.ogv";
  SphereScene scene(320, 240);
  {
    VideoWriter video(scene.window, path.string());
    EXPECT_EQ(video.frames(), 0);
    video.finish();
  }
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_EQ(std::filesystem::file_size(path), 0u);
}

}  // namespace palpa::ui
