# Case files: TOML (toml++, a compiled library in Debian) -> bem::Problem + SolverOptions
# + DynamicsOptions.
# toml++ stays PRIVATE: no public io header includes it (detail/ headers are internal).
find_package(tomlplusplus REQUIRED)

add_library(mrfluid_io
  config.cpp schema.cpp positions_file.cpp units.cpp
  detail/case_table.cpp detail/overrides.cpp detail/suggest.cpp)
add_library(mrfluid::io ALIAS mrfluid_io)
set_target_properties(mrfluid_io PROPERTIES EXPORT_NAME io OUTPUT_NAME mrfluid_io)
target_include_directories(mrfluid_io PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                             $<INSTALL_INTERFACE:include>)
# dynamics: Case carries a DynamicsOptions, and particles.count places particles with
# dynamics::random_placement.
target_link_libraries(mrfluid_io PUBLIC mrfluid::bem mrfluid::dynamics
                      PRIVATE tomlplusplus::tomlplusplus $<BUILD_INTERFACE:mrfluid_settings>)
