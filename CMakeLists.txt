cmake_minimum_required(VERSION 3.25)
project(omnidp VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wshadow)
option(OMNIDP_WERROR "Treat compiler warnings as errors (the CI build: make test WERROR=ON)" OFF)
if(OMNIDP_WERROR)
  add_compile_options(-Werror)
endif()
# omnidp is built where it runs (make on the robot's or the lab's computer): use the CPU's vector
# units (the policy step is ~1.5x faster with AVX2/FMA). One flag for every target: Eigen's
# alignment is part of its ABI. -DOMNIDP_NATIVE=OFF for binaries meant for other machines.
option(OMNIDP_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=native OMNIDP_HAS_MARCH_NATIVE)
if(OMNIDP_NATIVE AND OMNIDP_HAS_MARCH_NATIVE)
  # Without AVX-512: GCC 12 warns inside its own AVX-512 headers when Eigen uses them (a false
  # positive), and AVX2 + FMA already give the speed-up.
  add_compile_options(-march=native -mno-avx512f)
endif()

# Sanitizer and fuzzing builds (make test-asan, test-tsan, fuzz), each in its own build folder.
# OMNIDP_SANITIZE applies to every target; the HDF5 plugin stays uninstrumented (it is loaded into
# Debian's h5py and h5dump, which are not). OMNIDP_FUZZ adds libFuzzer's coverage to every target
# and builds the fuzz_<parser> targets (clang only).
set(OMNIDP_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")
option(OMNIDP_FUZZ "Build the libFuzzer targets fuzz_<parser> (clang)" OFF)
if(OMNIDP_SANITIZE)
  add_compile_options(-fsanitize=${OMNIDP_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${OMNIDP_SANITIZE})
  add_compile_definitions(OMNIDP_SANITIZED=1)  # tests may run fewer repetitions and judge real-time pace more loosely (never other checks)
endif()
if(OMNIDP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OMNIDP_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
# For targets loaded by programs that are not instrumented (the HDF5 plugin).
set(OMNIDP_NO_SANITIZE_FLAGS "")
if(OMNIDP_SANITIZE OR OMNIDP_FUZZ)
  set(OMNIDP_NO_SANITIZE_FLAGS -fno-sanitize=all)
endif()

# Build against the serial HDF5: libpcl-dev pulls the OpenMPI variant, which pkg-config may then prefer.
set(HDF5_PREFER_PARALLEL FALSE)
set(HDF5_ROOT /usr/lib/x86_64-linux-gnu/hdf5/serial)
find_package(HDF5 REQUIRED COMPONENTS C)
if(HDF5_IS_PARALLEL)
  message(FATAL_ERROR "omnidp needs the serial HDF5 (found a parallel one: ${HDF5_C_LIBRARIES})")
endif()
find_package(zstd REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(fastrtps REQUIRED)
find_package(fastcdr REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Debian's mujoco CMake package names include paths of packages it does not depend on: link the
# library directly.
find_library(MUJOCO_LIBRARY mujoco REQUIRED)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
find_package(CycloneDDS REQUIRED)  # tests only: the independent DDS peer
find_program(IDLC idlc REQUIRED)

set(OMNIDP_VERSION ${PROJECT_VERSION})

enable_testing()
add_subdirectory(core)
add_subdirectory(dataset)
add_subdirectory(robot)
add_subdirectory(lidar)
add_subdirectory(sim)
add_subdirectory(teleop)
add_subdirectory(xr)
add_subdirectory(recorder)
add_subdirectory(session)
add_subdirectory(view)
add_subdirectory(browse)
add_subdirectory(validation)
add_subdirectory(converters)
add_subdirectory(replay)
add_subdirectory(inference)
add_subdirectory(apps/omnidp)
# The benchmarks (make bench) build with the rest; the sanitizer builds leave them out (they run
# no benchmark, and a sanitizer's timings would say nothing).
option(OMNIDP_BENCH "Build the benchmarks in bench/ (make bench)" ON)
if(OMNIDP_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(tests)
