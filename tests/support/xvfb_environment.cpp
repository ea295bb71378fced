// A GoogleTest environment that gives the tests an X display: the one in DISPLAY when it
// answers, else a private Xvfb started for this process and stopped at the end. VTK renders
// only through X here, so the view tests and the offscreen commands they run need one.
// gtest first: X11's `#define None 0L` would break gtest's internal::None.
#include <gtest/gtest.h>
// clang-format off
#include <X11/Xlib.h>
// clang-format on
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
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
    // A display number of this process's own, so that tests run in parallel do not race for
    // the same one; the next ones if it is taken.
    const int first = 1000 + static_cast<int>(getpid() % 20000);
    for (int number = first; number < first + 20 && m_pid <= 0; ++number) start(number);
    ASSERT_GT(m_pid, 0) << "Xvfb did not start (is the xvfb package installed?)";
    ASSERT_TRUE(displayAnswers()) << "Xvfb display " << std::getenv("DISPLAY")
                                  << " does not answer";
  }
  void TearDown() override {
    if (m_pid <= 0) return;
    kill(m_pid, SIGTERM);
    waitpid(m_pid, nullptr, 0);
    m_pid = -1;
  }

 private:
  // Starts Xvfb on :number and waits until it accepts connections; m_pid stays -1 if not.
  void start(int number) {
    int fds[2];
    if (pipe(fds) != 0) return;
    const pid_t pid = fork();
    if (pid < 0) return;
    if (pid == 0) {
      // The server dies with this process, and holds none of its output pipes: ctest waits
      // for those to close. -noreset: by default an X server resets when its last client
      // leaves, and a connection opened during the reset fails.
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, STDOUT_FILENO);
      dup2(null, STDERR_FILENO);
      close(fds[0]);
      const std::string display = ":" + std::to_string(number);
      const std::string fd = std::to_string(fds[1]);
      execlp("Xvfb", "Xvfb", display.c_str(), "-displayfd", fd.c_str(), "-screen", "0",
             "1920x1200x24", "-nolisten", "tcp", "-noreset", static_cast<char*>(nullptr));
      _exit(127);
    }
    close(fds[1]);
    // Xvfb writes its display number once it accepts connections, or exits when the number
    // is taken.
    std::string written;
    char c;
    while (read(fds[0], &c, 1) == 1 && c != '\n') written += c;
    close(fds[0]);
    if (written != std::to_string(number)) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
      return;
    }
    m_pid = pid;
    setenv("DISPLAY", (":" + written).c_str(), 1);
  }

  pid_t m_pid = -1;
};

[[maybe_unused]] ::testing::Environment* const g_xvfb =
    ::testing::AddGlobalTestEnvironment(new XvfbEnvironment);

}  // namespace
