find_package(Eigen3 REQUIRED NO_MODULE)

add_library(mrfluid_bem
  problem.cpp cell_grid.cpp gauss_legendre.cpp layer_weights.cpp discretization.cpp
  near_field.cpp preconditioner.cpp gmres.cpp solver.cpp density_field.cpp disjoint_sets.cpp)
add_library(mrfluid::bem ALIAS mrfluid_bem)
set_target_properties(mrfluid_bem PROPERTIES EXPORT_NAME bem OUTPUT_NAME mrfluid_bem)
target_include_directories(mrfluid_bem PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                              $<INSTALL_INTERFACE:include>)
# Eigen is header-only: a build-time dependency, left out of the installed package.
target_link_libraries(mrfluid_bem PUBLIC mrfluid::engine PRIVATE TBB::tbb
                      $<BUILD_INTERFACE:Eigen3::Eigen> $<BUILD_INTERFACE:mrfluid_settings>)
# Complex division by the textbook formula rather than libgcc's __divdc3 (C99 Annex G
# overflow and NaN handling, 5% of a dynamics profile): the kernels divide distances
# between points of a box of size 1e-3..1e4, far from overflow.
target_compile_options(mrfluid_bem PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fcx-limited-range>)
mrfluid_install_module(mrfluid_bem bem)
