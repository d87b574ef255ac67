# The Python module `ordinate` (pybind11 from Debian), built into build/python/ordinate so
# that PYTHONPATH=build/python imports it, and installed by `cmake --install` into the
# prefix's dist-packages. Built for /usr/bin/python3, the interpreter that sees Debian's
# numpy (the first python3 on PATH may be another one).
set(PYBIND11_FINDPYTHON ON)
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(ORDINATE_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/ordinate)
pybind11_add_module(ordinate_python bindings.cpp)
set_target_properties(ordinate_python PROPERTIES OUTPUT_NAME _native
                      LIBRARY_OUTPUT_DIRECTORY ${ORDINATE_PYTHON_DIR})
target_link_libraries(ordinate_python PRIVATE ordinate_app ${VTK_LIBRARIES} ordinate_warnings)
target_compile_definitions(ordinate_python PRIVATE ORDINATE_VERSION="${PROJECT_VERSION}")
vtk_module_autoinit(TARGETS ordinate_python MODULES ${VTK_LIBRARIES})

# The package's Python half, copied beside the native part on every build.
add_custom_command(OUTPUT ${ORDINATE_PYTHON_DIR}/__init__.py
                   COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/ordinate/__init__.py
                           ${ORDINATE_PYTHON_DIR}/__init__.py
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ordinate/__init__.py)
add_custom_target(ordinate_python_package ALL DEPENDS ${ORDINATE_PYTHON_DIR}/__init__.py)
add_dependencies(ordinate_python ordinate_python_package)

set(ORDINATE_PYTHON_INSTALL_DIR
    lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/ordinate
    CACHE STRING "where `cmake --install` puts the Python package, relative to the prefix")
install(TARGETS ordinate_python LIBRARY DESTINATION ${ORDINATE_PYTHON_INSTALL_DIR})
install(FILES ordinate/__init__.py DESTINATION ${ORDINATE_PYTHON_INSTALL_DIR})
