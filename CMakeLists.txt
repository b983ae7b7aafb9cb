cmake_minimum_required(VERSION 3.22)
project(mrfluid VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Magnetorheological fluid simulation: boundary integrals, FMM, task graph")

# Install, tests and benchmarks only when mrfluid is the top project (fmt/spdlog style).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(MRFLUID_TOP_PROJECT ON)
else()
  set(MRFLUID_TOP_PROJECT OFF)
endif()

option(MRFLUID_BUILD_TESTS "Build the doctest unit tests" ${MRFLUID_TOP_PROJECT})
option(MRFLUID_BUILD_PERF "Build the benchmarks in perf/" ${MRFLUID_TOP_PROJECT})
option(MRFLUID_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(MRFLUID_TSAN "Build with ThreadSanitizer" OFF)
option(MRFLUID_NATIVE "Compile for the build machine's CPU (-march=native); off by default" OFF)
option(MRFLUID_INSTALL "Generate the install rules and the CMake package" ${MRFLUID_TOP_PROJECT})

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

include(cmake/mrfluid_settings.cmake)
include(cmake/mrfluid_install.cmake)
include(cmake/mrfluid_python.cmake)

# Headers live beside their implementation (fmm/tree.hpp next to fmm/tree.cpp) and are
# included as <mrfluid/fmm/tree.hpp>, in-tree and installed alike: the build include
# directory links each module folder under mrfluid/.
set(MRFLUID_INCLUDE_DIR ${PROJECT_BINARY_DIR}/include)
file(MAKE_DIRECTORY ${MRFLUID_INCLUDE_DIR}/mrfluid)
foreach(module fmm engine bem io dynamics)
  if(NOT EXISTS ${MRFLUID_INCLUDE_DIR}/mrfluid/${module})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${module} ${MRFLUID_INCLUDE_DIR}/mrfluid/${module} SYMBOLIC)
  endif()
endforeach()
# The umbrella header for host programs (docs/embedding.md), linked like the modules, and
# the version header generated beside it.
if(NOT EXISTS ${MRFLUID_INCLUDE_DIR}/mrfluid/mrfluid.hpp)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/mrfluid.hpp ${MRFLUID_INCLUDE_DIR}/mrfluid/mrfluid.hpp SYMBOLIC)
endif()
configure_file(cmake/version.hpp.in ${MRFLUID_INCLUDE_DIR}/mrfluid/version.hpp @ONLY)

add_subdirectory(fmm)
add_subdirectory(engine)
add_subdirectory(bem)
add_subdirectory(dynamics)
add_subdirectory(io)
add_subdirectory(app)

add_library(mrfluid INTERFACE)
add_library(mrfluid::mrfluid ALIAS mrfluid)
target_link_libraries(mrfluid INTERFACE mrfluid::fmm mrfluid::engine mrfluid::bem mrfluid::dynamics mrfluid::io)
mrfluid_install_package()

if(MRFLUID_BUILD_TESTS OR MRFLUID_BUILD_PERF)
  add_subdirectory(tests/support)
endif()
if(MRFLUID_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MRFLUID_BUILD_PERF)
  add_subdirectory(perf)
endif()
