# The mrfluid command (build/bin/mrfluid). The target is mrfluid_cli because `mrfluid` is
# the INTERFACE library that links every module.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_executable(mrfluid_cli main.cpp case_options.cpp solve_command.cpp solve_report.cpp
               run_command.cpp output_dir.cpp observables_csv.cpp trajectory.cpp progress.cpp
               run_summary.cpp run_analysis.cpp analyze_command.cpp plot_command.cpp
               run_checkpoint.cpp run_loop.cpp stop_request.cpp study.cpp study_command.cpp)
set_target_properties(mrfluid_cli PROPERTIES OUTPUT_NAME mrfluid)
target_compile_definitions(mrfluid_cli PRIVATE MRFLUID_VERSION="${PROJECT_VERSION}")
# mrfluid plot runs mrfluid_plot.py: installed in share/mrfluid, else from the source tree,
# with a Python that has h5py and matplotlib. The command looks again at run time
# (plot_command.cpp), so this is only the first guess.
mrfluid_python_with(plot_python "h5py, matplotlib")
target_compile_definitions(mrfluid_cli PRIVATE MRFLUID_PLOT_PYTHON="${plot_python}"
                           MRFLUID_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/mrfluid_plot.py")
target_link_libraries(mrfluid_cli PRIVATE mrfluid::io mrfluid::bem mrfluid::dynamics CLI11::CLI11
                      nlohmann_json::nlohmann_json mrfluid_settings)
mrfluid_install_program(mrfluid_cli)
include(GNUInstallDirs)
install(FILES mrfluid_plot.py DESTINATION ${CMAKE_INSTALL_DATADIR}/mrfluid)
