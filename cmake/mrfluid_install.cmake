# Installing mrfluid (docs/embedding.md): headers under include/mrfluid/<module>/, the module
# libraries, the mrfluid command, and a CMake package (mrfluidConfig.cmake) whose exported
# targets carry the same names as in-tree: mrfluid::fmm ... mrfluid::io, mrfluid::mrfluid.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(MRFLUID_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/mrfluid)
# Shared libraries (-DBUILD_SHARED_LIBS=ON): the installed command finds them beside it.
if(BUILD_SHARED_LIBS)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

# Every function is a no-op with MRFLUID_INSTALL off (mrfluid added to a host's build with
# add_subdirectory installs nothing into the host's prefix).

# One module: its library into the export set, its public headers (the module folder's
# *.hpp, detail/ left out) as real files: the build tree only links the folders.
function(mrfluid_install_module target module)
  if(NOT MRFLUID_INSTALL)
    return()
  endif()
  install(TARGETS ${target} EXPORT mrfluidTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mrfluid/${module}
          FILES_MATCHING PATTERN "*.hpp" PATTERN "detail" EXCLUDE)
endfunction()

# A command: bin/.
function(mrfluid_install_program target)
  if(MRFLUID_INSTALL)
    install(TARGETS ${target} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endfunction()

# The package: called once from the top CMakeLists.txt after every module is added.
function(mrfluid_install_package)
  if(NOT MRFLUID_INSTALL)
    return()
  endif()
  install(TARGETS mrfluid EXPORT mrfluidTargets)
  install(FILES ${PROJECT_SOURCE_DIR}/mrfluid.hpp ${MRFLUID_INCLUDE_DIR}/mrfluid/version.hpp
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/mrfluid)
  install(EXPORT mrfluidTargets NAMESPACE mrfluid:: FILE mrfluidTargets.cmake
          DESTINATION ${MRFLUID_INSTALL_CMAKEDIR})

  # A static library's private dependencies are still needed when the host links, so the
  # package config has to find them too; shared libraries hide them.
  get_target_property(io_type mrfluid_io TYPE)
  if(io_type STREQUAL "STATIC_LIBRARY")
    set(MRFLUID_STATIC_LIBRARIES ON)
  else()
    set(MRFLUID_STATIC_LIBRARIES OFF)
  endif()
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/mrfluidConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/mrfluidConfig.cmake
                                INSTALL_DESTINATION ${MRFLUID_INSTALL_CMAKEDIR})
  # 0.x: a minor version may change the API, so find_package(mrfluid 0.1) accepts 0.1.* only.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/mrfluidConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/mrfluidConfig.cmake
                ${PROJECT_BINARY_DIR}/mrfluidConfigVersion.cmake
          DESTINATION ${MRFLUID_INSTALL_CMAKEDIR})
endfunction()
