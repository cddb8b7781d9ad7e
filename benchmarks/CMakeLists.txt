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

# the batch engine against the one-world loop (bench_batch.py); bench_batch_prof builds the engine
# into the program with TT_BATCH_PROFILE (its passes timed), with the engine's own flags
add_executable(bench_batch batch/bench_batch.c)
target_link_libraries(bench_batch PRIVATE tiltri_core)
target_include_directories(bench_batch PRIVATE ../core/tests)
add_executable(bench_batch_prof batch/bench_batch.c)
target_link_libraries(bench_batch_prof PRIVATE tiltri_core)
target_include_directories(bench_batch_prof PRIVATE ../core/tests)
target_compile_definitions(bench_batch_prof PRIVATE TT_BATCH_PROFILE)
target_compile_options(bench_batch_prof PRIVATE -fno-math-errno ${TILTRI_BATCH_FLAGS_ALL})
# the vehicle's batch engine against the one-world loop (bench_batch_vehicle.c), and with its passes timed
add_executable(bench_batch_vehicle batch/bench_batch_vehicle.c)
target_link_libraries(bench_batch_vehicle PRIVATE tiltri_core)
target_include_directories(bench_batch_vehicle PRIVATE ../core/tests)
target_link_libraries(bench_batch_vehicle PRIVATE m)
add_executable(bench_batch_vehicle_prof batch/bench_batch_vehicle.c)
target_link_libraries(bench_batch_vehicle_prof PRIVATE tiltri_core m)
target_include_directories(bench_batch_vehicle_prof PRIVATE ../core/tests)
target_compile_definitions(bench_batch_vehicle_prof PRIVATE TT_BATCH_PROFILE)
target_compile_options(bench_batch_vehicle_prof PRIVATE -fno-math-errno ${TILTRI_BATCH_FLAGS_ALL})
