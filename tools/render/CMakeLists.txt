# `ddpgfd render`: MuJoCo's own renderer, offscreen, on a headless EGL context
# (Mesa's surfaceless platform: no X server), frames as PNG (libpng) and an
# animated GIF (giflib). scripts/setup installs libegl-dev, libegl-mesa0,
# libgl1-mesa-dri, libpng-dev and libgif-dev.
find_package(OpenGL REQUIRED COMPONENTS EGL)
find_package(nlohmann_json REQUIRED)
find_package(PNG REQUIRED)
find_package(GIF REQUIRED)
ddpgfd_add_library(render_tools SOURCES gl_context.cc scene_renderer.cc image_files.cc episode_render.cc
                   DEPS ddpgfd::train ddpgfd::sim ddpgfd::core ddpgfd::common OpenGL::EGL PNG::PNG GIF::GIF
                        nlohmann_json::nlohmann_json)
