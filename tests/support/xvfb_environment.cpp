// A GoogleTest environment that gives the tests an X display: the one in DISPLAY when it
// answers, else a private Xvfb started for this process and stopped at the end. VTK renders
// only through X here, so the view tests and the offscreen commands they run need one.
// gtest first: X11's `#define None 0L` would break gtest's internal::None.
#include <gtest/gtest.h>
// clang-format off
#include <X11/Xlib.h>
// clang-format on
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

bool displayAnswers() {
  const char* name = std::getenv("DISPLAY");
  if (name == nullptr || *name == '\0') return false;
  Display* display = XOpenDisplay(nullptr);
  if (display == nullptr) return false;
  XCloseDisplay(display);
  return true;
}

class XvfbEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    if (displayAnswers()) return;
    int fds[2];
    ASSERT_EQ(pipe(fds), 0);
    m_pid = fork();
    ASSERT_GE(m_pid, 0);
    if (m_pid == 0) {
      close(fds[0]);
      const std::string fd = std::to_string(fds[1]);
      execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "1920x1200x24", "-nolisten",
             "tcp", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    // Xvfb writes the display number it chose once it accepts connections.
    std::string number;
    char c;
    while (read(fds[0], &c, 1) == 1 && c != '\n') number += c;
    close(fds[0]);
    ASSERT_FALSE(number.empty()) << "Xvfb did not start (is the xvfb package installed?)";
    setenv("DISPLAY", (":" + number).c_str(), 1);
    ASSERT_TRUE(displayAnswers()) << "Xvfb display :" << number << " does not answer";
  }
  void TearDown() override {
    if (m_pid <= 0) return;
    kill(m_pid, SIGTERM);
    waitpid(m_pid, nullptr, 0);
    m_pid = -1;
  }

 private:
  pid_t m_pid = -1;
};

[[maybe_unused]] ::testing::Environment* const g_xvfb =
    ::testing::AddGlobalTestEnvironment(new XvfbEnvironment);

}  // namespace
