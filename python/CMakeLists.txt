# The Python module `import icedem` (python/README.md): the compiled part icedem._core (pybind11)
# and the Python package around it, laid out in <build>/python/icedem so that
# PYTHONPATH=<build>/python finds it. Python3 and pybind11 are found by the top-level
# CMakeLists.txt, for Python3_EXECUTABLE (Debian's /usr/bin/python3 by default).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 CONFIG REQUIRED)
message(STATUS "icedem: Python module for ${Python3_EXECUTABLE} (Python ${Python3_VERSION})")

set(ICEDEM_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/icedem)
pybind11_add_module(icedem_python_core MODULE
  src/module.cpp src/config_source.cpp src/run.cpp src/forward.cpp src/calibrate.cpp
  src/datasets.cpp src/study.cpp)
target_include_directories(icedem_python_core PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(icedem_python_core PRIVATE icedem_study icedem_calibrate icedem_parallel icedem_io
                      icedem_datasets icedem_dem)
target_compile_definitions(icedem_python_core PRIVATE ICEDEM_VERSION="${PROJECT_VERSION}")
set_target_properties(icedem_python_core PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${ICEDEM_PYTHON_DIR})

# The pure-Python part, copied beside the compiled one at every build.
file(GLOB ICEDEM_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/icedem/*)
add_custom_target(icedem_python ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ICEDEM_PYTHON_DIR}
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${ICEDEM_PY_FILES} ${ICEDEM_PYTHON_DIR}
  DEPENDS ${ICEDEM_PY_FILES} icedem_python_core
  COMMENT "icedem Python package in ${ICEDEM_PYTHON_DIR}")

configure_file(src/_build.py.in ${ICEDEM_PYTHON_DIR}/_build.py @ONLY)

# `make install` (cmake --install): where Debian's interpreter looks under the prefix
# (/usr/local/lib/python3.11/dist-packages for the default prefix).
set(ICEDEM_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Install directory of the icedem Python package, relative to the prefix")
install(DIRECTORY ${ICEDEM_PYTHON_DIR} DESTINATION ${ICEDEM_PYTHON_INSTALL_DIR}
        PATTERN "__pycache__" EXCLUDE)

# The pytest suite, run by the same interpreter the module was built for.
add_test(NAME python_pytest
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
         WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
set_tests_properties(python_pytest PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ICEDEM_CLI=$<TARGET_FILE:icedem>;ICEDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
