# palpa_haptics: devices, the servo loop, tools and safety.
add_library(palpa_haptics
  src/device_info.cpp
  src/force_safety.cpp
  src/grasp_builder.cpp
  src/keyframe_script.cpp
  src/mouse_device.cpp
  src/period_stats.cpp
  src/replay_capture.cpp
  src/replay_device.cpp
  src/scripted_device.cpp
  src/servo_loop.cpp
  src/tool_machine.cpp
  src/trajectory.cpp
)
target_include_directories(palpa_haptics PUBLIC include)
find_package(Threads REQUIRED)
target_link_libraries(palpa_haptics PUBLIC palpa_core Threads::Threads PRIVATE nlohmann_json::nlohmann_json)

# The OpenHaptics HD backend, where 3D Systems' SDK is installed. The SDK stays private: the
# backend's header does not include it. SYSTEM, because the SDK's headers are not -Werror clean.
find_path(HD_INCLUDE_DIR HD/hd.h)
find_library(HD_LIBRARY HD)
if(HD_INCLUDE_DIR AND HD_LIBRARY)
  target_sources(palpa_haptics PRIVATE src/openhaptics_device.cpp)
  target_include_directories(palpa_haptics SYSTEM PRIVATE ${HD_INCLUDE_DIR})
  target_link_libraries(palpa_haptics PRIVATE ${HD_LIBRARY})
  target_compile_definitions(palpa_haptics PUBLIC PALPA_HAVE_OPENHAPTICS)
endif()
