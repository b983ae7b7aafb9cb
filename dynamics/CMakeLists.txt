find_package(Eigen3 REQUIRED NO_MODULE)

add_library(mrfluid_dynamics contact_projection.cpp forces.cpp placement.cpp rkc.cpp simulation.cpp stiffness_estimate.cpp
                             relaxation_fit.cpp)
add_library(mrfluid::dynamics ALIAS mrfluid_dynamics)
set_target_properties(mrfluid_dynamics PROPERTIES EXPORT_NAME dynamics OUTPUT_NAME mrfluid_dynamics)
target_include_directories(mrfluid_dynamics PUBLIC $<BUILD_INTERFACE:${MRFLUID_INCLUDE_DIR}>
                                                   $<INSTALL_INTERFACE:include>)
# Eigen (header only, relaxation_fit.cpp's Levenberg-Marquardt) stays out of the headers.
target_link_libraries(mrfluid_dynamics PUBLIC mrfluid::bem PRIVATE $<BUILD_INTERFACE:mrfluid_settings>
                      $<BUILD_INTERFACE:Eigen3::Eigen>)
mrfluid_install_module(mrfluid_dynamics dynamics)
