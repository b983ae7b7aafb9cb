# Data paths for test_io_config, and end-to-end tests of the mrfluid command.
target_compile_definitions(test_io_config PRIVATE
  MRFLUID_IO_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  MRFLUID_DOCS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../docs")
# test_io_h5md reads the files back through the HDF5 C API.
find_package(HDF5 REQUIRED COMPONENTS C)
target_link_libraries(test_io_h5md PRIVATE hdf5::hdf5)

find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(check ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_solve.py)
set(mrfluid $<TARGET_FILE:mrfluid_cli>)
set(data ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME app_solve_json COMMAND ${check} json ${mrfluid} ${data}/two_free.toml)
add_test(NAME app_solve_summary COMMAND ${check} summary ${mrfluid} ${data}/two_free.toml)
add_test(NAME app_solve_bad_syntax COMMAND ${check} bad ${mrfluid} ${data}/bad_syntax.toml)
add_test(NAME app_solve_unknown_set COMMAND ${check} bad ${mrfluid} ${data}/two_free.toml
                                            --set solver.acuracy=1e-4)
add_test(NAME app_solve_missing_case COMMAND ${check} bad ${mrfluid} ${data}/no_such_case.toml)
add_test(NAME app_solve_overlap COMMAND ${check} bad ${mrfluid} ${data}/two_free.toml
                                        --set "particles.positions=[[0, 0], [1.5, 0]]")
