# bvhtok::preview: stick-figure rendering of BVH clips (contact sheets as PNG, animations as GIF).
# Depends on bvhtok::skeleton and bvhtok::motion; GLM (camera matrices), stb_image_write (PNG) and
# giflib (GIF) are private.
find_package(glm REQUIRED)
find_package(GIF REQUIRED)
find_path(BVHTOK_STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED)
bvhtok_module(preview
  src/camera.cpp
  src/image.cpp
  src/render.cpp
  src/text.cpp
  src/plot.cpp
)
target_include_directories(bvhtok_preview PRIVATE ${BVHTOK_STB_INCLUDE_DIR})
target_link_libraries(bvhtok_preview PUBLIC bvhtok::motion bvhtok::skeleton
                      PRIVATE $<BUILD_INTERFACE:glm::glm> GIF::GIF nlohmann_json::nlohmann_json)
