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
# Memory-safety builds (scripts/test-sanitizers.sh, docs/reliability.md): everything in
# this build (core, Pinocchio unit, extension, tests) with AddressSanitizer and UBSan, and
# the libFuzzer targets of cpp/fuzz (clang only; the fuzzed sources get
# -fsanitize=fuzzer-no-link,address,undefined).
option(FLEXJOINT_SANITIZE "Build with -fsanitize=address,undefined (a separate build dir)" OFF)
option(FLEXJOINT_FUZZ "Build the libFuzzer targets of cpp/fuzz (clang)" OFF)
set(FLEXJOINT_OPT -O3)
if(FLEXJOINT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
  # Eigen stops trusting glibc's 16-byte aligned malloc under ASan and switches to its own
  # aligned allocation (a different layout): objects that the wheel's uninstrumented
  # libpinocchio allocates and this build frees (pinocchio::Model) then corrupt the heap.
  # ASan's malloc is 16-byte aligned like glibc's: keep the ABI of the libraries.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  set(FLEXJOINT_OPT -O1)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Pinocchio, Eigen and Boost come from the PyPI wheels (pin, cmeel-eigen, ...), which
# install a CMake prefix at <site-packages>/cmeel.prefix.
# The prefix is looked up on the building interpreter's sys.path, not in its site-packages
# folder: under pip's build isolation the build requirements (pin, cmeel-eigen, ...) live
# in a temporary overlay on sys.path, and the target environment may have none of them.
# Every cmeel.prefix found is searched, the first one first.
if(NOT FLEXJOINT_CMEEL_PREFIX)
  find_package(Python 3.10 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c "import os, sys; sys.stdout.write(';'.join(dict.fromkeys(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isfile(os.path.join(p, 'cmeel.prefix', 'lib', 'cmake', 'pinocchio', 'pinocchioConfig.cmake')))))"
    OUTPUT_VARIABLE FLEXJOINT_CMEEL_PREFIX)
  if(NOT FLEXJOINT_CMEEL_PREFIX)
    message(FATAL_ERROR "flexjoint: no cmeel.prefix with Pinocchio on ${Python_EXECUTABLE}'s "
                        "sys.path: install the build requirements (pip install pin==4.1.0 "
                        "cmeel-eigen cmeel-urdfdom-headers) or set FLEXJOINT_CMEEL_PREFIX")
  endif()
endif()
list(APPEND CMAKE_PREFIX_PATH ${FLEXJOINT_CMEEL_PREFIX})
list(GET FLEXJOINT_CMEEL_PREFIX 0 FLEXJOINT_CMEEL_PREFIX_0)
message(STATUS "flexjoint: cmeel prefix ${FLEXJOINT_CMEEL_PREFIX}")

find_package(Eigen3 REQUIRED NO_MODULE)
# Boost.JSON parses the design documents (cpp/src/design_json.cpp): the boost_json
# config of the same cmeel prefix (the Boost that Pinocchio's wheels ship); the shared
# library sits beside libpinocchio, where the extension's RPATH already points.
find_package(boost_json CONFIG REQUIRED)
if(FLEXJOINT_FUZZ)
  # a fuzzing build holds the fuzz targets only (no Pinocchio, extension or tests)
  add_subdirectory(cpp/fuzz)
  return()
endif()
find_package(pinocchio REQUIRED)

# --- core library (everything but Pinocchio compiles in seconds) ----------------------
# Every cpp/src/*.cpp except the Pinocchio unit belongs to the core; each is named after
# its header in cpp/include/flexjoint/ (a new concept only adds files).
file(GLOB FLEXJOINT_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
list(FILTER FLEXJOINT_CORE_SOURCES EXCLUDE REGEX "pinocchio_.*\\.cpp$")
add_library(flexjoint_core STATIC ${FLEXJOINT_CORE_SOURCES})
target_include_directories(flexjoint_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
                                                $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/kernels>
                                                $<INSTALL_INTERFACE:include>)
target_link_libraries(flexjoint_core PUBLIC Eigen3::Eigen ${CMAKE_DL_LIBS})  # dlopen: CompiledBlock
target_link_libraries(flexjoint_core PRIVATE Boost::json)  # the design reader
target_compile_options(flexjoint_core PRIVATE ${FLEXJOINT_OPT} -Wall -Wextra)
# The batched lanes' AVX2+FMA code (cpp/src/batch.cpp) is bit-identical to the one-at-a-time
# engine only if no multiply-add is fused where the scalar code does not fuse one.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/batch.cpp PROPERTIES COMPILE_OPTIONS
                            -ffp-contract=off)

# --- the single translation unit that includes Pinocchio ------------------------------
# FLEXJOINT_PINOCCHIO_LIBRARY: the libflexjoint_pinocchio.a of another build of the same
# sources, linked instead of compiling the unit again (the sanitizer build reuses the main
# build's: that unit alone takes minutes to compile with ASan; it is then not instrumented).
file(GLOB FLEXJOINT_PIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/pinocchio_*.cpp)
set(FLEXJOINT_PINOCCHIO_LIBRARY "" CACHE FILEPATH "prebuilt libflexjoint_pinocchio.a (optional)")
if(FLEXJOINT_PINOCCHIO_LIBRARY)
  add_library(flexjoint_pinocchio STATIC IMPORTED GLOBAL)
  set_target_properties(flexjoint_pinocchio PROPERTIES IMPORTED_LOCATION "${FLEXJOINT_PINOCCHIO_LIBRARY}")
  target_link_libraries(flexjoint_pinocchio INTERFACE flexjoint_core pinocchio::pinocchio)
else()
  add_library(flexjoint_pinocchio STATIC ${FLEXJOINT_PIN_SOURCES})
  target_link_libraries(flexjoint_pinocchio PUBLIC flexjoint_core PRIVATE pinocchio::pinocchio)
  target_compile_options(flexjoint_pinocchio PRIVATE ${FLEXJOINT_OPT})
endif()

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
  if(FLEXJOINT_SANITIZE)
    # nanobind's Eigen caster memcpy()s from the null data pointer of an empty array (0
    # bytes, nanobind/eigen/dense.h): UBSan's nonnull check is off for the bindings only
    target_compile_options(_core PRIVATE -fno-sanitize=nonnull-attribute)
  endif()
  # libpinocchio and Boost live in <site-packages>/cmeel.prefix/lib; the module is
  # installed at <site-packages>/flexjoint/_core*.so.
  set_target_properties(_core PROPERTIES
    INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib"
    BUILD_WITH_INSTALL_RPATH OFF)
  # component "python": the only one a wheel installs (pyproject.toml install.components)
  install(TARGETS _core LIBRARY DESTINATION flexjoint COMPONENT python)
  # the control-law kernels, which flexjoint export copies into the generated C
  install(DIRECTORY cpp/kernels/ DESTINATION flexjoint/_kernels COMPONENT python
          FILES_MATCHING PATTERN "*.h")
endif()

# --- C++ package: cmake --install <build> --prefix P --component dev -------------------
# Headers, both static libraries and a relocatable CMake package config in
# P/lib/cmake/flexjoint (docs/cpp-package.md):
#   find_package(flexjoint CONFIG REQUIRED)
#   target_link_libraries(app PRIVATE flexjoint::core)
# flexjoint::core is the core with its Pinocchio unit (flexjoint::flexjoint_pinocchio,
# flexjoint::flexjoint_core) and their dependencies (Eigen3, pinocchio: found again by the
# package config, with this build's cmeel prefix as a hint).
include(CMakePackageConfigHelpers)
target_compile_features(flexjoint_core PUBLIC cxx_std_17)
add_library(flexjoint_package INTERFACE)
target_link_libraries(flexjoint_package INTERFACE flexjoint_pinocchio flexjoint_core)
set_target_properties(flexjoint_package PROPERTIES EXPORT_NAME core)
add_library(flexjoint::core ALIAS flexjoint_package)
if(NOT FLEXJOINT_PINOCCHIO_LIBRARY)  # a build that borrows the Pinocchio unit installs nothing
install(TARGETS flexjoint_core flexjoint_pinocchio flexjoint_package EXPORT flexjointTargets
        ARCHIVE DESTINATION lib COMPONENT dev)
install(DIRECTORY cpp/include/flexjoint DESTINATION include COMPONENT dev
        FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY cpp/kernels/ DESTINATION include COMPONENT dev FILES_MATCHING PATTERN "fj_*.h")
set(FLEXJOINT_CMAKE_DIR lib/cmake/flexjoint)
install(EXPORT flexjointTargets NAMESPACE flexjoint:: DESTINATION ${FLEXJOINT_CMAKE_DIR}
        COMPONENT dev)
configure_package_config_file(cmake/flexjointConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/flexjointConfig.cmake INSTALL_DESTINATION ${FLEXJOINT_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/flexjointConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/flexjointConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/flexjointConfigVersion.cmake
        DESTINATION ${FLEXJOINT_CMAKE_DIR} COMPONENT dev)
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
  set_target_properties(flexjoint_cpp_tests PROPERTIES BUILD_RPATH "${FLEXJOINT_CMEEL_PREFIX_0}/lib")
  add_test(NAME cpp_unit_tests COMMAND flexjoint_cpp_tests)
  set(FLEXJOINT_PANDA_URDF
    "${FLEXJOINT_CMEEL_PREFIX_0}/share/example-robot-data/robots/panda_description/urdf/panda.urdf")
  target_compile_definitions(flexjoint_cpp_tests PRIVATE
    FLEXJOINT_PANDA_URDF_DEFAULT="${FLEXJOINT_PANDA_URDF}")
  set_tests_properties(cpp_unit_tests PROPERTIES ENVIRONMENT
    "FLEXJOINT_PANDA_URDF=${FLEXJOINT_PANDA_URDF}")

  # the C++ examples: the same CMakeLists that builds them out of tree against the
  # installed package (tests/core/test_cpp_package.py) links flexjoint::core here
  add_subdirectory(cpp/examples)
endif()
