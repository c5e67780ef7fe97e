# The Python module `bbn` (issue 17; python/): a pybind11 extension bbn._bbn plus the pure-Python
# package around it, assembled in build/python/bbn (`make python`), so that
# PYTHONPATH=build/python python3 -c "import bbn" works without installing anything.
#
# The interpreter: Debian's /usr/bin/python3 when it exists (its dist-packages hold NumPy, pytest
# and Matplotlib from the python3-* packages), unless Python3_EXECUTABLE is given. A python3 found
# first on PATH (pyenv, a virtualenv) would lack them.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(BBN_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
file(GLOB BBN_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/python/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (the module links the static libraries, built without it;
# an LTO link of them would only be slower) and no stripping.
pybind11_add_module(bbn_python MODULE NO_EXTRAS ${BBN_PYTHON_SOURCES})
set_target_properties(bbn_python PROPERTIES OUTPUT_NAME _bbn
                      LIBRARY_OUTPUT_DIRECTORY ${BBN_PYTHON_DIR}/bbn)
target_include_directories(bbn_python PRIVATE ${CMAKE_SOURCE_DIR}/python/src)
# Large allocations on transparent huge pages, as in bbn's executables (tools/alloc/huge_pages.cpp):
# without them bbn.sample(10**6) sampled about 20 % slower than the CLI (docs/BENCHMARKS.md,
# "Python overhead"). The version script exports PyInit__bbn only, so the replacement operator new
# is local to the module: it serves the module's own code, never the interpreter's or another
# extension's (and every path ends in malloc/free, so memory crossing the boundary stays valid).
if(NOT BBN_SANITIZE)
  target_sources(bbn_python PRIVATE ${CMAKE_SOURCE_DIR}/tools/alloc/huge_pages.cpp)
endif()
target_link_options(bbn_python PRIVATE
                    "LINKER:--version-script=${CMAKE_SOURCE_DIR}/cmake/python_module.map")
set_property(TARGET bbn_python APPEND PROPERTY LINK_DEPENDS ${CMAKE_SOURCE_DIR}/cmake/python_module.map)
target_link_libraries(bbn_python PRIVATE bbn_cli_lib bbn)
target_compile_options(bbn_python PRIVATE ${BBN_WARNINGS})
target_compile_definitions(bbn_python PRIVATE BBN_VERSION="${PROJECT_VERSION}")

# The pure-Python files (python/bbn/*.py, the .pyi stubs, py.typed) are copied beside the
# extension; configure_file copies again whenever one changes.
file(GLOB BBN_PYTHON_FILES CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR}/python/bbn
     ${CMAKE_SOURCE_DIR}/python/bbn/*)
foreach(f ${BBN_PYTHON_FILES})
  configure_file(${CMAKE_SOURCE_DIR}/python/bbn/${f} ${BBN_PYTHON_DIR}/bbn/${f} COPYONLY)
endforeach()

# Installed into the interpreter's dist-packages under the prefix, as Debian lays it out:
# /usr/lib/python3/dist-packages for the prefix /usr, PREFIX/lib/python3.X/dist-packages
# otherwise (for /usr/local, a directory Debian's python3 already searches).
# BBN_PYTHON_INSTALL_DIR (relative to the prefix) overrides it.
if(NOT DEFINED BBN_PYTHON_INSTALL_DIR)
  if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
    set(BBN_PYTHON_INSTALL_DIR lib/python3/dist-packages)
  else()
    set(BBN_PYTHON_INSTALL_DIR
        lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
  endif()
endif()
install(TARGETS bbn_python LIBRARY DESTINATION ${BBN_PYTHON_INSTALL_DIR}/bbn)
foreach(f ${BBN_PYTHON_FILES})
  install(FILES ${BBN_PYTHON_DIR}/bbn/${f} DESTINATION ${BBN_PYTHON_INSTALL_DIR}/bbn)
endforeach()

# The Python tests (tests/python, pytest) and examples (examples/python), labelled python.
if(BBN_BUILD_TESTS)
  file(GLOB BBN_PYTESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/python/test_*.py)
  foreach(t ${BBN_PYTESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME Python.${name}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(Python.${name} PROPERTIES LABELS python TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${BBN_PYTHON_DIR};BBN_CLI=$<TARGET_FILE:bbn_cli>;BBN_SOURCE_DIR=${CMAKE_SOURCE_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
