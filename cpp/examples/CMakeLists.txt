# The C++ examples, one executable (and one ctest test) per *.cpp.  Two ways to build them:
#  - inside flexjoint's own build (the top-level CMakeLists.txt adds this folder), linking
#    the targets of the build tree;
#  - as a project of its own against the installed package, like any consumer
#    (docs/cpp-package.md; tests/core/test_cpp_package.py does this):
#      cmake --install <flexjoint build> --prefix P --component dev
#      cmake -S cpp/examples -B build-examples -DCMAKE_PREFIX_PATH=P
#      cmake --build build-examples && ctest --test-dir build-examples
# The examples read their controller designs from data/*.json, as printed by
# `flexjoint design ... --json` (the command of each file: data/README.md).
cmake_minimum_required(VERSION 3.18)
if(NOT TARGET flexjoint::core)
  project(flexjoint_examples LANGUAGES CXX)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  find_package(flexjoint CONFIG REQUIRED)
  enable_testing()
endif()

file(GLOB FLEXJOINT_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${FLEXJOINT_EXAMPLES})
  get_filename_component(ex ${src} NAME_WE)
  add_executable(example_${ex} ${src})
  target_link_libraries(example_${ex} PRIVATE flexjoint::core)
  target_compile_options(example_${ex} PRIVATE -Wall -Wextra)
  # the default design files (each example also takes the path of one as its argument)
  target_compile_definitions(example_${ex} PRIVATE
    FLEXJOINT_EXAMPLES_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_test(NAME example_${ex} COMMAND example_${ex})
endforeach()
