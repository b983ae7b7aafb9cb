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

# mrfluid run: check_run.py reads trajectory.h5 with h5py (cmake/mrfluid_python.cmake).
mrfluid_python_with(h5py_python "h5py, tomllib")
if(NOT h5py_python)
  # Fail the tests rather than skip them: a missing package must be seen.
  message(WARNING "no Python with h5py and tomllib (python3-h5py, Python >= 3.11): the "
                  "app_run_* tests will fail")
  set(h5py_python ${Python3_EXECUTABLE})
endif()
set(check_run ${h5py_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_run.py)
foreach(mode run force check si)
  add_test(NAME app_run_${mode} COMMAND ${check_run} ${mode} ${mrfluid} ${data}/tiny_run.toml)
endforeach()

# Checkpoints and mrfluid run --resume (issue 5): the checkpoint file's round trip, then
# check_resume.py end to end: a SIGKILL at a random moment, a SIGTERM and a SIGINT, and
# --resume against an uninterrupted run, the refusals of --resume, output.dimension = 3,
# and trajectory.xmf,
# read by ParaView's pvpython (Debian python3-paraview) where it is installed.
mrfluid_test(test_io_checkpoint test_checkpoint.cpp)
target_link_libraries(test_io_checkpoint PRIVATE hdf5::hdf5)
set(check_resume ${h5py_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_resume.py)
foreach(mode kill stop errors dim3)
  add_test(NAME app_resume_${mode} COMMAND ${check_resume} ${mode} ${mrfluid}
                                           ${data}/tiny_run.toml)
endforeach()
add_test(NAME app_resume_kill0 COMMAND ${check_resume} kill0 ${mrfluid}
                                       ${PROJECT_SOURCE_DIR}/examples/seed-10.toml)
# A kill at each write call of a few frames (tear_writes.c preloaded). Not under the
# sanitizers: their runtime must come first in the process, and what is tested is the
# file HDF5 leaves, not the engine's memory.
if(NOT MRFLUID_SANITIZE AND NOT MRFLUID_TSAN AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(tear_writes MODULE tear_writes.cpp)
  target_link_libraries(tear_writes PRIVATE ${CMAKE_DL_LIBS})
  add_test(NAME app_resume_tear COMMAND ${check_resume} tear ${mrfluid} ${data}/tiny_run.toml
                                        $<TARGET_FILE:tear_writes>)
endif()
find_program(PVPYTHON pvpython)
if(PVPYTHON)
  add_test(NAME app_run_xdmf COMMAND ${check_resume} xdmf ${mrfluid} ${data}/tiny_run.toml
                                     ${PVPYTHON})
else()
  # Still the XML against the HDF5 file; the ParaView half needs python3-paraview.
  message(WARNING "pvpython not found (python3-paraview): app_run_xdmf checks the XML only")
  add_test(NAME app_run_xdmf COMMAND ${check_resume} xdmf ${mrfluid} ${data}/tiny_run.toml)
endif()

# mrfluid analyze and plot (check_analyze.py): a real run of the tiny case, and the seed's
# five cases as configs of runs with synthetic observables of known fits. plot finds its
# own Python with h5py and matplotlib; the script itself needs only the standard library.
set(check_analyze ${h5py_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_analyze.py)
add_test(NAME app_analyze_run COMMAND ${check_analyze} run ${mrfluid} ${data}/tiny_run.toml)
add_test(NAME app_analyze_seed COMMAND ${check_analyze} seed ${mrfluid}
                                       ${PROJECT_SOURCE_DIR}/examples)
# The seed's cases (examples/seed-*.toml) are valid run configs with the seed's counts.
foreach(case 05:170 10:341 15:511 20:682 30:1024)
  string(REPLACE ":" ";" case ${case})
  list(GET case 0 pct)
  list(GET case 1 count)
  add_test(NAME app_seed_${pct}_check
           COMMAND ${mrfluid} run --check ${PROJECT_SOURCE_DIR}/examples/seed-${pct}.toml)
  set_tests_properties(app_seed_${pct}_check PROPERTIES PASS_REGULAR_EXPRESSION
                       "^ok: .*seed-${pct}.toml: ${count} particles, .* t_end = 0.09 s")
endforeach()

# mrfluid study (issue 6; check_study.py): the --quick variant of the seed's study end to
# end (every run's outputs, study.json and study.md, skip on a second invocation, a killed
# --threads 1 study continued to the exact positions of a --threads 2 one), and bad study
# files (exit 2, the key and line named).
set(check_study ${h5py_python} ${CMAKE_CURRENT_SOURCE_DIR}/check_study.py)
foreach(mode run errors)
  add_test(NAME app_study_${mode} COMMAND ${check_study} ${mode} ${mrfluid}
                                          ${PROJECT_SOURCE_DIR}/examples/seed-study.toml)
endforeach()
# A study that varies one key ([vary]): examples/gap-study.toml's --quick variant.
add_test(NAME app_study_vary COMMAND ${check_study} vary ${mrfluid}
                                     ${PROJECT_SOURCE_DIR}/examples/gap-study.toml)
