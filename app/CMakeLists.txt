# The mrfluid command (build/bin/mrfluid). The target is mrfluid_cli because `mrfluid` is
# the INTERFACE library that links every module.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(mrfluid_cli main.cpp case_options.cpp solve_command.cpp solve_report.cpp
               run_command.cpp output_dir.cpp observables_csv.cpp trajectory.cpp progress.cpp
               run_summary.cpp run_checkpoint.cpp)
set_target_properties(mrfluid_cli PROPERTIES OUTPUT_NAME mrfluid)
target_compile_definitions(mrfluid_cli PRIVATE MRFLUID_VERSION="${PROJECT_VERSION}")
target_link_libraries(mrfluid_cli PRIVATE mrfluid::io mrfluid::bem mrfluid::dynamics CLI11::CLI11
                      nlohmann_json::nlohmann_json mrfluid_settings)
mrfluid_install_program(mrfluid_cli)
