# mrfluid_python_with(<var> "<import list>"): the first Python that can import the given
# modules, or "" if none can. The Python CMake finds first may lack them (a pyenv, a venv),
# while Debian's python3-h5py and python3-matplotlib are for /usr/bin/python3, so both
# are tried in that order.
function(mrfluid_python_with out imports)
  find_package(Python3 COMPONENTS Interpreter)
  set(found "")
  foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
    execute_process(COMMAND ${candidate} -c "import ${imports}" RESULT_VARIABLE missing
                    OUTPUT_QUIET ERROR_QUIET)
    if(missing EQUAL 0)
      set(found ${candidate})
      break()
    endif()
  endforeach()
  set(${out} "${found}" PARENT_SCOPE)
endfunction()
