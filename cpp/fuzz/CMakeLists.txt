# libFuzzer targets (FLEXJOINT_FUZZ=ON, clang): the design reader and the signal tables,
# the two parts of the core that read untrusted input.  Each target links only the core
# sources it needs, compiled again with coverage, ASan and UBSan (a separate build dir:
# scripts/test-sanitizers.sh).  Seed corpora: corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "FLEXJOINT_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(FJ_SRC ${PROJECT_SOURCE_DIR}/cpp/src)
set(FJ_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                  -fno-omit-frame-pointer -g -O1)
# the sources the reader's factories (MotorDOB, ClassicDOB) need
add_library(flexjoint_fuzz_core STATIC ${FJ_SRC}/design_json.cpp ${FJ_SRC}/dfilter.cpp
            ${FJ_SRC}/dob.cpp ${FJ_SRC}/block.cpp ${FJ_SRC}/signal.cpp)
target_include_directories(flexjoint_fuzz_core PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include
                                                  ${PROJECT_SOURCE_DIR}/cpp/kernels)
target_link_libraries(flexjoint_fuzz_core PUBLIC Eigen3::Eigen Boost::json)
target_compile_options(flexjoint_fuzz_core PRIVATE ${FJ_FUZZ_FLAGS})
foreach(t fuzz_design_json fuzz_signal)
  add_executable(${t} ${t}.cpp)
  target_link_libraries(${t} PRIVATE flexjoint_fuzz_core)
  target_compile_options(${t} PRIVATE ${FJ_FUZZ_FLAGS})
  target_link_options(${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
