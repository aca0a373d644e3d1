# The Python module's pytest suite: one ctest entry per test file (ctest runs them in parallel),
# each against the C++ result on the same input. The C++ side comes from the command-line tools
# and from small reference programs (pyref_<part>.cpp) that run the same library call in C++ and
# write what it returned.
execute_process(COMMAND "${OFFROAD_PYTHON_EXECUTABLE}" -c "import pytest"
  RESULT_VARIABLE _offroad_pytest_missing OUTPUT_QUIET ERROR_QUIET)
if(_offroad_pytest_missing)
  message(FATAL_ERROR "the Python tests need pytest for ${OFFROAD_PYTHON_EXECUTABLE} "
                      "(Debian: apt install python3-pytest), or configure with -DOFFROAD_BUILD_PYTHON=OFF")
endif()

set(OFFROAD_PYREF_DIR "${PROJECT_BINARY_DIR}/tests/pyref")

# offroad_add_pyref(<part>): the reference program tests/python/pyref_<part>.cpp.
function(offroad_add_pyref part)
  set(target "offroad_pyref_${part}")
  add_executable(${target} "pyref_${part}.cpp")
  target_link_libraries(${target} PRIVATE offroad::offroad offroad_warnings)
  target_compile_options(${target} PRIVATE ${OFFROAD_PYTHON_OPTIONS})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${OFFROAD_PYREF_DIR}")
  add_dependencies(offroad_python ${target})
endfunction()

# offroad_add_pytest(<name> <file.py>)
function(offroad_add_pytest name file)
  add_test(NAME "python.${name}"
    COMMAND "${OFFROAD_PYTHON_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/${file}")
  set_tests_properties("python.${name}" PROPERTIES ENVIRONMENT
    "PYTHONPATH=${OFFROAD_PYTHON_PATH};OFFROAD_DATA_DIR=${OFFROAD_DATA_DIR};OFFROAD_BIN_DIR=${PROJECT_BINARY_DIR}/bin;OFFROAD_PYREF_DIR=${OFFROAD_PYREF_DIR};PYTHONDONTWRITEBYTECODE=1")
endfunction()

# Each part of the module (python/CMakeLists.txt) has its test_<part>.py, and where its C++ side
# needs a program, pyref_<part>.cpp; only the parts built are tested.
foreach(part IN LISTS OFFROAD_PYTHON_PARTS)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/pyref_${part}.cpp")
    offroad_add_pyref(${part})
  endif()
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/test_${part}.py")
    offroad_add_pytest(${part} "test_${part}.py")
  endif()
endforeach()

# Tests across parts, run when every part they use is built.
function(offroad_add_pytest_needing name file)
  foreach(part IN LISTS ARGN)
    if(NOT part IN_LIST OFFROAD_PYTHON_PARTS)
      return()
    endif()
  endforeach()
  offroad_add_pytest(${name} ${file})
endfunction()
# examples/python/ as a user runs them.
offroad_add_pytest_needing(examples test_examples.py io mapping costmap evaluation)
# The GIL released around mapping, rasterizing, planning and fusing.
offroad_add_pytest_needing(gil test_gil.py mapping planning estimation)
