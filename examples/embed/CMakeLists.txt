# A host program that embeds mrfluid through its installed CMake package: a project of its
# own, never added to mrfluid's build (scripts/test.sh builds it against an install).
#   cmake --install build --prefix /opt/mrfluid
#   cmake -S examples/embed -B embed-build -DCMAKE_PREFIX_PATH=/opt/mrfluid
#   cmake --build embed-build && embed-build/embed
cmake_minimum_required(VERSION 3.22)
project(mrfluid_embed LANGUAGES CXX)

find_package(mrfluid 0.1 REQUIRED)

add_executable(embed main.cpp)
target_compile_features(embed PRIVATE cxx_std_20)
target_link_libraries(embed PRIVATE mrfluid::mrfluid)
