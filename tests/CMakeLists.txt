# Helpers every suite shares (tests/common).
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/common)
# Each test program is compiled as unity files of up to 8 sources: GoogleTest's and our headers'
# inline functions once per unity file, not once per source (about a third less CPU for the tests'
# builds with clang and ASan). Helpers at file scope are then visible to the files after them in
# the same program: give each a name no other file of that program uses.
set(CMAKE_UNITY_BUILD ON)
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
# GCC's -Wsubobject-linkage is meant for a header that puts an anonymous-namespace type into a
# class every includer sees; a unity file includes each source once, so the TEST_F class built on
# a fixture in the source's anonymous namespace is not that case.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wno-subobject-linkage>)
endif()
add_subdirectory(core)
add_subdirectory(dataset)
add_subdirectory(apps)
add_subdirectory(robot)
add_subdirectory(lidar)
add_subdirectory(teleop)
add_subdirectory(sim)
add_subdirectory(recorder)
add_subdirectory(session)
add_subdirectory(view)
add_subdirectory(browse)
add_subdirectory(xr)
add_subdirectory(validation)
add_subdirectory(converters)
add_subdirectory(replay)
add_subdirectory(inference)
add_subdirectory(fuzz)
