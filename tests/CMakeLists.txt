find_package(doctest REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(mrfluid_doctest_main STATIC doctest_main.cpp)
target_link_libraries(mrfluid_doctest_main PUBLIC doctest::doctest)

# One executable per component, each a ctest test.
function(mrfluid_test_executable name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE mrfluid::mrfluid mrfluid_testing mrfluid_doctest_main
                        nlohmann_json::nlohmann_json mrfluid_settings)
endfunction()
function(mrfluid_test name)
  mrfluid_test_executable(${name} ${ARGN})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

mrfluid_test(test_fmm_tree fmm/test_tree.cpp)
mrfluid_test(test_fmm_kernels fmm/test_kernels.cpp)
mrfluid_test(test_task_graph engine/test_task_graph.cpp)
mrfluid_test(test_fmm_schedule engine/test_fmm_schedule.cpp)
mrfluid_test(test_fmm_accuracy engine/test_fmm_accuracy.cpp)
mrfluid_test(test_fmm_edge_cases engine/test_fmm_edge_cases.cpp)
mrfluid_test(test_fmm_circles engine/test_fmm_circles.cpp)
mrfluid_test(test_engine_buffer engine/test_buffer.cpp)
# The output worker needs the engine alone, so that CI's ThreadSanitizer build
# (scripts/test.sh) compiles little besides it.
add_executable(test_serial_worker engine/test_serial_worker.cpp)
target_link_libraries(test_serial_worker PRIVATE mrfluid::engine mrfluid_doctest_main
                      mrfluid_settings)
add_test(NAME test_serial_worker COMMAND test_serial_worker)

mrfluid_test(test_bem_gmres bem/test_gmres.cpp)
mrfluid_test(test_bem_layer_weights bem/test_layer_weights.cpp)
mrfluid_test(test_bem_single_disk bem/test_single_disk.cpp)

mrfluid_test(test_io_config io/test_config.cpp)
mrfluid_test(test_io_config_dynamics io/test_config_dynamics.cpp)
mrfluid_test(test_io_h5md io/test_h5md.cpp)
mrfluid_test(test_io_logging io/test_logging.cpp)
add_subdirectory(io)  # test_io_config's data paths; end-to-end tests of the mrfluid command
mrfluid_test(test_bem_two_disks bem/test_two_disks.cpp)
mrfluid_test(test_bem_box bem/test_box.cpp)
mrfluid_test(test_bem_density_field bem/test_density_field.cpp)
mrfluid_test(test_bem_disjoint_sets bem/test_disjoint_sets.cpp)
mrfluid_test(test_bem_surface_gaps bem/test_surface_gaps.cpp)
# The slow cases of test_dynamics as tests of their own, so that ctest -j runs them
# side by side.
mrfluid_test_executable(test_dynamics dynamics/test_dynamics.cpp)
add_test(NAME test_dynamics COMMAND test_dynamics "--test-case-exclude=random*,the Lyapunov*")
add_test(NAME test_dynamics_random COMMAND test_dynamics "--test-case=random*")
add_test(NAME test_dynamics_lyapunov COMMAND test_dynamics "--test-case=the Lyapunov*")
mrfluid_test(test_relaxation_fit dynamics/test_relaxation_fit.cpp)
mrfluid_test(test_dynamics_rkc dynamics/test_rkc.cpp)
mrfluid_test(test_dynamics_stiffness dynamics/test_stiffness_estimate.cpp)
mrfluid_test(test_dynamics_contacts dynamics/test_contact_projection.cpp)
