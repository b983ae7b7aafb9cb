find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
add_executable(fmm_bench fmm_bench.cpp)
target_link_libraries(fmm_bench PRIVATE mrfluid::mrfluid mrfluid_testing CLI11::CLI11
                      nlohmann_json::nlohmann_json mrfluid_settings)

add_executable(bem_bench bem_bench.cpp)
target_link_libraries(bem_bench PRIVATE mrfluid::mrfluid CLI11::CLI11 nlohmann_json::nlohmann_json
                      mrfluid_settings)

add_executable(dynamics_bench dynamics_bench.cpp)
target_link_libraries(dynamics_bench PRIVATE mrfluid::mrfluid CLI11::CLI11
                      nlohmann_json::nlohmann_json mrfluid_settings)

add_executable(jacobian_probe jacobian_probe.cpp)
target_link_libraries(jacobian_probe PRIVATE mrfluid::mrfluid CLI11::CLI11
                      nlohmann_json::nlohmann_json Eigen3::Eigen mrfluid_settings)

add_executable(w_step_probe w_step_probe.cpp)
target_link_libraries(w_step_probe PRIVATE mrfluid::mrfluid CLI11::CLI11
                      nlohmann_json::nlohmann_json Eigen3::Eigen mrfluid_settings)

add_executable(local_force_probe local_force_probe.cpp)
target_link_libraries(local_force_probe PRIVATE mrfluid::mrfluid CLI11::CLI11 mrfluid_settings)

add_executable(recycle_probe recycle_probe.cpp)
target_link_libraries(recycle_probe PRIVATE mrfluid::mrfluid CLI11::CLI11 Eigen3::Eigen
                      mrfluid_settings)

add_executable(circle_m2p_probe circle_m2p_probe.cpp)
target_link_libraries(circle_m2p_probe PRIVATE mrfluid::mrfluid CLI11::CLI11 mrfluid_settings)
