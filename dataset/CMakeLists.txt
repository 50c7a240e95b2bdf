# dataset: the episode format, its writer, reader, recovery and the HDF5 Zstandard filter.
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/omnidp/version.hpp @ONLY)

add_library(omnidp_zstd_codec OBJECT src/zstd_codec.cpp)
target_include_directories(omnidp_zstd_codec PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(omnidp_zstd_codec PRIVATE zstd::libzstd_shared)

# The project's one HDF5 wrapper (omnidp/dataset/h5.hpp): the episode format, the exporters and
# the policy weights use it. Static, and linked privately: not part of the episode API.
add_library(omnidp_h5 STATIC src/h5.cpp)
add_library(omnidp::h5 ALIAS omnidp_h5)
set_target_properties(omnidp_h5 PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(omnidp_h5 PUBLIC include ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(omnidp_h5 PUBLIC ${HDF5_C_LIBRARIES})

add_library(omnidp_dataset
  src/episode_reader.cpp
  src/episode_summary.cpp
  src/episode_writer.cpp
  src/file_lock.cpp
  src/format.cpp
  src/frame_alignment.cpp
  src/point_chunk_locator.cpp
  src/recovery.cpp
  src/schema.cpp
  src/sim_state.cpp
  src/zstd_filter.cpp
  $<TARGET_OBJECTS:omnidp_zstd_codec>)
add_library(omnidp::dataset ALIAS omnidp_dataset)
target_include_directories(omnidp_dataset
  PUBLIC include ${CMAKE_CURRENT_BINARY_DIR}/generated
  PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(omnidp_dataset PUBLIC omnidp::core PRIVATE omnidp::h5 ${HDF5_C_LIBRARIES} zstd::libzstd_shared)

# The same codec as a loadable HDF5 plugin: HDF5_PLUGIN_PATH=<dir of this library>.
# Its own copy of the codec: in a sanitizer build the plugin alone stays uninstrumented.
add_library(omnidp_h5zstd MODULE src/zstd_plugin.cpp src/zstd_codec.cpp)
target_compile_options(omnidp_h5zstd PRIVATE ${OMNIDP_NO_SANITIZE_FLAGS})
target_link_options(omnidp_h5zstd PRIVATE ${OMNIDP_NO_SANITIZE_FLAGS})
set_target_properties(omnidp_h5zstd PROPERTIES
  OUTPUT_NAME h5zstd PREFIX lib
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/hdf5-plugins)
target_include_directories(omnidp_h5zstd PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(omnidp_h5zstd PRIVATE ${HDF5_C_LIBRARIES} zstd::libzstd_shared)
