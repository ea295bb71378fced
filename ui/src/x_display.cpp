// The X display, asked directly (Xlib, GLX): kept apart from the VTK code, whose headers
// clash with Xlib's macros.
#include "x_display.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "palpa/ui/organ_view.h"
// After Eigen (through organ_view.h): Xlib's macros (Success, None) would break it.
// clang-format off
#include <GL/glx.h>
#include <X11/Xlib.h>
// clang-format on

namespace palpa::ui {

void requireDisplay() {
  Display* display = XOpenDisplay(nullptr);
  if (display == nullptr) {
    const char* name = std::getenv("DISPLAY");
    throw std::runtime_error(std::string("no X display to render through (DISPLAY=") +
                             (name != nullptr ? name : "") +
                             "); on a headless machine run under xvfb-run, as scripts/run does");
  }
  XCloseDisplay(display);
}

bool displayOffersStereo() {
  Display* display = XOpenDisplay(nullptr);
  if (display == nullptr) return false;
  const int attributes[] = {GLX_STEREO,   True, GLX_DOUBLEBUFFER, True, GLX_RENDER_TYPE,
                            GLX_RGBA_BIT, None};
  int count = 0;
  GLXFBConfig* configs = glXChooseFBConfig(display, DefaultScreen(display), attributes, &count);
  if (configs != nullptr) XFree(configs);
  XCloseDisplay(display);
  return count > 0;
}

}  // namespace palpa::ui
