# converters: episodes -> DP3/iDP3 zarr (c-blosc), ACT and robomimic HDF5; xr_teleoperate import.
find_library(BLOSC_LIBRARY blosc REQUIRED)
find_package(Threads REQUIRED)
add_library(omnidp_converters
  src/act_hdf5_sink.cpp
  src/cloud_image.cpp
  src/dp3_zarr_sink.cpp
  src/export.cpp
  src/export_sink.cpp
  src/import_xr_teleoperate.cpp
  src/robomimic_sink.cpp
  src/selection.cpp
  src/zarr_array.cpp)
add_library(omnidp::converters ALIAS omnidp_converters)
target_include_directories(omnidp_converters PUBLIC include PRIVATE ${HDF5_C_INCLUDE_DIRS})
# Its header names only standard types: every link is private.
target_link_libraries(omnidp_converters PRIVATE omnidp::dataset omnidp::robot omnidp::h5 ${BLOSC_LIBRARY} ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json Threads::Threads)
