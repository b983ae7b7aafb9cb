# Case files: TOML (toml++, a compiled library in Debian) -> bem::Problem + SolverOptions
# + DynamicsOptions; the H5MD trajectory writer (HDF5 C API); the "mrfluid" logger.
# toml++ and HDF5 stay PRIVATE: no public io header includes them (detail/ headers are
# internal). spdlog is PUBLIC: io::logger() hands out an spdlog::logger.
find_package(tomlplusplus REQUIRED)
# FindHDF5 test-compiles a C file to learn the C library's flags, so C must be enabled
# (no C source of mrfluid is built).
enable_language(C)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(spdlog REQUIRED)

add_library(mrfluid_io
  config.cpp schema.cpp positions_file.cpp units.cpp h5md_writer.cpp checkpoint.cpp xdmf.cpp
  logging.cpp study_file.cpp
  detail/case_table.cpp detail/overrides.cpp detail/suggest.cpp detail/hdf5.cpp)
add_library(mrfluid::io ALIAS mrfluid_io)
set_target_properties(mrfluid_io PROPERTIES EXPORT_NAME io OUTPUT_NAME mrfluid_io)
target_include_directories(mrfluid_io PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                             $<INSTALL_INTERFACE:include>)
# dynamics: Case carries a DynamicsOptions, and particles.count places particles with
# dynamics::random_placement.
target_link_libraries(mrfluid_io PUBLIC mrfluid::bem mrfluid::dynamics spdlog::spdlog
                      PRIVATE tomlplusplus::tomlplusplus hdf5::hdf5
                      $<BUILD_INTERFACE:mrfluid_settings>)
mrfluid_install_module(mrfluid_io io)
