# validation: is an episode fit for training? Checks beyond the contract, and previews.
find_package(ZLIB REQUIRED)
find_package(Freetype REQUIRED)  # the preview's labels (libfreetype-dev; the font: fonts-dejavu-core)
add_library(omnidp_validation src/validate.cpp src/preview.cpp src/image.cpp)
add_library(omnidp::validation ALIAS omnidp_validation)
target_include_directories(omnidp_validation PUBLIC include)
target_link_libraries(omnidp_validation PRIVATE omnidp::dataset omnidp::robot ZLIB::ZLIB Freetype::Freetype nlohmann_json::nlohmann_json)
