# The Python extension module `offroad` (pybind11): a separate target over the header-only
# library, built only with -DOFFROAD_BUILD_PYTHON=ON, so a C++ consumer never needs Python.
# The package lands in ${PROJECT_BINARY_DIR}/python/offroad/ (the compiled _offroad module and
# the pure-Python files beside it): PYTHONPATH=build/python is enough to `import offroad`.

# The interpreter the module is built for. Debian's apt installs numpy and pytest for
# /usr/bin/python3, so scripts/test passes -DPython3_EXECUTABLE=/usr/bin/python3; a user picks
# theirs the same way.
find_package(Python3 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy"
  RESULT_VARIABLE _offroad_numpy_missing OUTPUT_QUIET ERROR_QUIET)
if(_offroad_numpy_missing)
  message(FATAL_ERROR "OFFROAD_BUILD_PYTHON: ${Python3_EXECUTABLE} cannot import numpy "
                      "(Debian: apt install python3-numpy, and -DPython3_EXECUTABLE=/usr/bin/python3)")
endif()
# Found after Python3, pybind11 uses that interpreter (its FindPython mode).
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "OFFROAD_BUILD_PYTHON needs pybind11 (Debian: apt install pybind11-dev)")
endif()

# The module is the list of its parts: bind_<part>.cpp each registers one layer of the data flow.
# All parts by default; a shorter list builds a smaller module while one part is being worked on.
set(OFFROAD_PYTHON_PARTS core io mapping planning estimation pipeline costmap evaluation
  CACHE STRING "Parts of the Python module to build (python/src/bind_<part>.cpp); core is always first")
set(_offroad_parts_inc "${CMAKE_CURRENT_BINARY_DIR}/generated/bind_parts.inc")
set(_offroad_parts_text "")
set(_offroad_part_sources "")
foreach(part IN LISTS OFFROAD_PYTHON_PARTS)
  string(APPEND _offroad_parts_text "OFFROAD_PYTHON_PART(${part})\n")
  list(APPEND _offroad_part_sources "src/bind_${part}.cpp")
endforeach()
file(GENERATE OUTPUT "${_offroad_parts_inc}" CONTENT "${_offroad_parts_text}")

# NO_EXTRAS: no link-time optimisation (a minute of link on two cores for no measured gain: the
# hot loops are inlined within each part).
pybind11_add_module(offroad_python MODULE NO_EXTRAS src/module.cpp ${_offroad_part_sources})
target_include_directories(offroad_python PRIVATE src "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(offroad_python PRIVATE offroad::offroad offroad_warnings)
# CI's time: the module and its test programs are front-end heavy (pybind11, and the pipeline's
# templates), and -O1 compiles them in about 0.7 x the time of -O3 (bind_pipeline.cpp: 55 s
# against 77 s). The tests compare against C++ built with the same options, and against the tools
# built at -O3; a user's build keeps the build type's options (empty by default).
set(OFFROAD_PYTHON_OPTIONS "" CACHE STRING "Extra compile options of the Python module and its test programs")
target_compile_options(offroad_python PRIVATE ${OFFROAD_PYTHON_OPTIONS})
set(OFFROAD_PYTHON_PACKAGE_DIR "${PROJECT_BINARY_DIR}/python/offroad")
set_target_properties(offroad_python PROPERTIES
  OUTPUT_NAME _offroad
  LIBRARY_OUTPUT_DIRECTORY "${OFFROAD_PYTHON_PACKAGE_DIR}"
  CXX_VISIBILITY_PRESET hidden)

# The pure-Python files of the package, copied beside the module (re-copied when they change).
file(GLOB _offroad_py_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/offroad/*.py")
foreach(py_file IN LISTS _offroad_py_files)
  get_filename_component(name "${py_file}" NAME)
  configure_file("${py_file}" "${OFFROAD_PYTHON_PACKAGE_DIR}/${name}" COPYONLY)
endforeach()
set(OFFROAD_PYTHON_PATH "${PROJECT_BINARY_DIR}/python" PARENT_SCOPE)
set(OFFROAD_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" PARENT_SCOPE)
