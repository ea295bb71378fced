#pragma once

namespace palpa::ui {

// Whether the display has a double-buffered quad-buffer (GLX_STEREO) visual. Asked of GLX
// directly: a VTK window that asked for one and was refused would have to be closed and
// opened again, which VTK 9.1 does not survive on every X server.
bool displayOffersStereo();

}  // namespace palpa::ui
