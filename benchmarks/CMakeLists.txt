# C benchmarks of the core: `cmake -S benchmarks -B build/bench && cmake --build build/bench`
cmake_minimum_required(VERSION 3.18)
project(tiltri_bench C)
set(TILTRI_BUILD_TESTS OFF CACHE BOOL "" FORCE)
add_subdirectory(../core core)

foreach(variant "" "_f32")
  add_executable(bench_step${variant} step/bench_step.c)
  target_link_libraries(bench_step${variant} PRIVATE tiltri_core${variant})
  target_compile_options(bench_step${variant} PRIVATE -O2)
  target_include_directories(bench_step${variant} PRIVATE ../core/tests)
endforeach()
