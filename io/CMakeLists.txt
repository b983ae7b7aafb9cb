# Case files: TOML (toml++, a compiled library in Debian) -> bem::Problem + SolverOptions.
# toml++ stays PRIVATE: no public io header includes it (detail/ headers are internal).
find_package(tomlplusplus REQUIRED)

add_library(mrfluid_io
  config.cpp schema.cpp positions_file.cpp units.cpp
  detail/case_table.cpp detail/overrides.cpp detail/suggest.cpp)
add_library(mrfluid::io ALIAS mrfluid_io)
set_target_properties(mrfluid_io PROPERTIES EXPORT_NAME io OUTPUT_NAME mrfluid_io)
target_include_directories(mrfluid_io PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                             $<INSTALL_INTERFACE:include>)
target_link_libraries(mrfluid_io PUBLIC mrfluid::bem PRIVATE tomlplusplus::tomlplusplus
                      $<BUILD_INTERFACE:mrfluid_settings>)
