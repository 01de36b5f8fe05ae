cmake_minimum_required(VERSION 3.18)
project(flexjoint LANGUAGES CXX VERSION 0.1.0)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FLEXJOINT_BUILD_TESTS "Build the C++ unit tests and the C++ example" ON)
option(FLEXJOINT_BUILD_PYTHON "Build the Python extension" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Pinocchio, Eigen and Boost come from the PyPI wheels (pin, cmeel-eigen, ...), which
# install a CMake prefix at <site-packages>/cmeel.prefix.
if(NOT FLEXJOINT_CMEEL_PREFIX)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c "import sysconfig, sys; sys.stdout.write(sysconfig.get_paths()['purelib'] + '/cmeel.prefix')"
    OUTPUT_VARIABLE FLEXJOINT_CMEEL_PREFIX)
endif()
list(APPEND CMAKE_PREFIX_PATH "${FLEXJOINT_CMEEL_PREFIX}")
message(STATUS "flexjoint: cmeel prefix ${FLEXJOINT_CMEEL_PREFIX}")

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(pinocchio REQUIRED)

# --- core library (everything but Pinocchio compiles in seconds) ----------------------
# Every cpp/src/*.cpp except the Pinocchio unit belongs to the core; each is named after
# its header in cpp/include/flexjoint/ (a new concept only adds files).
file(GLOB FLEXJOINT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
list(FILTER FLEXJOINT_CORE_SOURCES EXCLUDE REGEX "pinocchio_.*\\.cpp$")
add_library(flexjoint_core STATIC ${FLEXJOINT_CORE_SOURCES})
target_include_directories(flexjoint_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(flexjoint_core PUBLIC Eigen3::Eigen)
target_compile_options(flexjoint_core PRIVATE -O3 -Wall -Wextra)

# --- the single translation unit that includes Pinocchio ------------------------------
file(GLOB FLEXJOINT_PIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/pinocchio_*.cpp)
add_library(flexjoint_pinocchio STATIC ${FLEXJOINT_PIN_SOURCES})
target_link_libraries(flexjoint_pinocchio PUBLIC flexjoint_core PRIVATE pinocchio::pinocchio)
target_compile_options(flexjoint_pinocchio PRIVATE -O3)

# --- Python extension ----------------------------------------------------------------
if(FLEXJOINT_BUILD_PYTHON)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
  find_package(nanobind CONFIG REQUIRED)
  # cpp/python/module.cpp and one bind_<concept>.cpp per header of the core
  file(GLOB FLEXJOINT_BIND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/python/*.cpp)
  nanobind_add_module(_core NOMINSIZE ${FLEXJOINT_BIND_SOURCES})
  target_link_libraries(_core PRIVATE flexjoint_pinocchio flexjoint_core)
  # libpinocchio and Boost live in <site-packages>/cmeel.prefix/lib; the module is
  # installed at <site-packages>/flexjoint/_core*.so.
  set_target_properties(_core PROPERTIES
    INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib"
    BUILD_WITH_INSTALL_RPATH OFF)
  install(TARGETS _core LIBRARY DESTINATION flexjoint)
endif()

# --- C++ tests and example -----------------------------------------------------------
if(FLEXJOINT_BUILD_TESTS)
  enable_testing()
  find_path(DOCTEST_INCLUDE_DIR doctest/doctest.h)
  if(NOT DOCTEST_INCLUDE_DIR)
    message(FATAL_ERROR "doctest not found: install Debian's doctest-dev (scripts/setup.sh does)")
  endif()
  file(GLOB FLEXJOINT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/tests/*.cpp)
  add_executable(flexjoint_cpp_tests ${FLEXJOINT_TEST_SOURCES})
  target_include_directories(flexjoint_cpp_tests PRIVATE ${DOCTEST_INCLUDE_DIR})
  target_link_libraries(flexjoint_cpp_tests PRIVATE flexjoint_pinocchio flexjoint_core)
  set_target_properties(flexjoint_cpp_tests PROPERTIES BUILD_RPATH "${FLEXJOINT_CMEEL_PREFIX}/lib")
  add_test(NAME cpp_unit_tests COMMAND flexjoint_cpp_tests)
  set(FLEXJOINT_PANDA_URDF
    "${FLEXJOINT_CMEEL_PREFIX}/share/example-robot-data/robots/panda_description/urdf/panda.urdf")
  target_compile_definitions(flexjoint_cpp_tests PRIVATE
    FLEXJOINT_PANDA_URDF_DEFAULT="${FLEXJOINT_PANDA_URDF}")
  set_tests_properties(cpp_unit_tests PROPERTIES ENVIRONMENT
    "FLEXJOINT_PANDA_URDF=${FLEXJOINT_PANDA_URDF}")

  file(GLOB FLEXJOINT_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/examples/*.cpp)
  foreach(src ${FLEXJOINT_EXAMPLES})
    get_filename_component(ex ${src} NAME_WE)
    add_executable(example_${ex} ${src})
    target_link_libraries(example_${ex} PRIVATE flexjoint_pinocchio flexjoint_core)
    set_target_properties(example_${ex} PROPERTIES BUILD_RPATH "${FLEXJOINT_CMEEL_PREFIX}/lib")
    add_test(NAME example_${ex} COMMAND example_${ex})
  endforeach()
endif()
