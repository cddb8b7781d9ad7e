cmake_minimum_required(VERSION 3.18)
project(tiltri_core C)

option(TILTRI_BUILD_TESTS "Build the C unit tests (ctest)" ON)
option(TILTRI_BUILD_EXAMPLES "Build examples/embedded and run it as a test" ON)
option(TILTRI_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(TILTRI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# The three sides of the core, each a folder (docs/extending.md): the flight software, which
# `make embedded` builds alone for a flight controller; the simulated world; and the digital
# loop with the registry that joins them. A flight file never includes a world header
# (tests/test_layout.py).
file(GLOB TILTRI_FLIGHT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/flight/*.c)
file(GLOB TILTRI_WORLD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/world/*.c)
file(GLOB TILTRI_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/*.c)
# The loop first, then the world, then the flight software: the order of the objects sets the code
# layout after link-time optimisation, and measured, it moves the vehicle's run by 20 % (flight
# first: 23.5 ms a 20 s run, this order 19.4 ms, benchmarks/README.md).
set(TILTRI_CORE_SOURCES ${TILTRI_SIM_SOURCES} ${TILTRI_WORLD_SOURCES} ${TILTRI_FLIGHT_SOURCES})

# Warnings are errors in the core. Never -ffast-math: the finite checks must hold.
set(TILTRI_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Werror)

# Link-time optimisation lets the laws inline the shared outer loop and the plant its
# helpers across files (about 7 % off a paper run, make bench).
include(CheckIPOSupported)
check_ipo_supported(RESULT TILTRI_IPO OUTPUT TILTRI_IPO_WHY LANGUAGES C)

function(tiltri_core_library name type)
  add_library(${name} ${type} ${TILTRI_CORE_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  # -fno-math-errno: libm never sets errno for us (sqrt inlines); -fno-semantic-interposition:
  # calls inside the library may be inlined although it is shared; -fno-tree-vectorize:
  # the loops are 3 long and vectorising them measured slower (make bench).
  target_compile_options(${name} PRIVATE ${TILTRI_WARNINGS} -fno-math-errno
    $<$<C_COMPILER_ID:GNU>:-fno-semantic-interposition> $<$<CONFIG:Release>:-fno-tree-vectorize>)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET default)
  if(TILTRI_IPO AND NOT TILTRI_SANITIZE)
    set_target_properties(${name} PROPERTIES INTERPROCEDURAL_OPTIMIZATION_RELEASE ON)
  endif()
  if(type STREQUAL "SHARED" AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang" AND NOT APPLE)
    # calls between the library's own functions bind locally (no PLT), libm calls skip the PLT
    target_compile_options(${name} PRIVATE -fno-plt)
    target_link_options(${name} PRIVATE -Wl,-Bsymbolic-functions)
  endif()
  if(NOT WIN32)
    target_link_libraries(${name} PUBLIC m)
  endif()
endfunction()

# the vehicle's RK4 runs over 19 states: there vectorising the stage sums pays (make bench)
set_source_files_properties(src/world/vehicle.c PROPERTIES COMPILE_OPTIONS "$<$<CONFIG:Release>:-ftree-vectorize>")

# The batch engine (src/sim/batch.c, tt_batch.h) runs the one-world math across worlds in SIMD
# lanes: vectorised, but every operation rounded as in the one-world build (-ffp-contract=off: no
# FMA; never fast-math); -fno-trapping-math lets if-conversion compute a branch not taken (no value
# changes); out of link-time optimisation, so that its flags and the compiler's vectorisation
# report (TILTRI_BATCH_REPORT) are its own. -mavx2 (4 doubles a vector) where the building machine
# has AVX2 (TILTRI_BATCH_AVX2).
include(CheckCSourceRuns)
check_c_source_runs("int main(void) { return __builtin_cpu_supports(\"avx2\") ? 0 : 1; }" TILTRI_HOST_AVX2)
option(TILTRI_BATCH_AVX2 "Build the batch engine with -mavx2 (the building machine's CPU has it)" ${TILTRI_HOST_AVX2})
option(TILTRI_BATCH_REPORT "Write the compiler's vectorisation report of the batch engine (batch_vec.txt in the build folder)" OFF)
set(TILTRI_BATCH_FLAGS -ffp-contract=off -fno-trapping-math)
if(TILTRI_SANITIZE)
  # the sanitizers check the same operations without the forced inlining and unrolling that make
  # the lanes vectorise: instrumented, those took minutes of compilation a file
  list(APPEND TILTRI_BATCH_FLAGS -DTT_BATCH_LIGHT=1)
endif()
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  list(APPEND TILTRI_BATCH_FLAGS -fopenmp-simd -DTT_BATCH_OMP_SIMD=1 -fno-lto)
  if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
    # no end-of-scope clobbers of the inlined pieces' local arrays: with them GCC 12 does not
    # if-convert the law's loops (measured: tt_st_chi's branches kept RASTC's front scalar)
    list(APPEND TILTRI_BATCH_FLAGS -fstack-reuse=none -fallow-store-data-races)
  endif()
  if(TILTRI_BATCH_AVX2)
    list(APPEND TILTRI_BATCH_FLAGS -mavx2)
  endif()
endif()
if(TILTRI_BATCH_REPORT AND CMAKE_C_COMPILER_ID STREQUAL "GNU")
  list(APPEND TILTRI_BATCH_FLAGS -fopt-info-vec-all=${CMAKE_CURRENT_BINARY_DIR}/batch_vec.txt)
endif()
set_source_files_properties(src/sim/batch.c PROPERTIES COMPILE_OPTIONS
  "$<$<CONFIG:Release>:-ftree-vectorize>;${TILTRI_BATCH_FLAGS}")
# the vehicle's batch engine (src/sim/batch_vehicle.c, tt_batch_vehicle.h): the same flags
set_source_files_properties(src/sim/batch_vehicle.c PROPERTIES COMPILE_OPTIONS
  "$<$<CONFIG:Release>:-ftree-vectorize>;${TILTRI_BATCH_FLAGS}")
# for benchmarks/batch, which builds the engine once more with its pass counters
set(TILTRI_BATCH_FLAGS_ALL "-ftree-vectorize;${TILTRI_BATCH_FLAGS}" CACHE INTERNAL "the batch engine's flags")

# double controllers (default) and float controllers (TT_SINGLE_PRECISION); or, with
# TILTRI_PREBUILT, the two libraries already built by this file in a folder (the ones the Python
# package installed: `make test-core` runs the C tests against what the package ships, without
# building the libraries a second time)
set(TILTRI_PREBUILT "" CACHE PATH "folder of libtiltri_core.so and libtiltri_core_f32.so to test instead of building them")
if(TILTRI_PREBUILT AND NOT TILTRI_SANITIZE)
  foreach(name tiltri_core tiltri_core_f32)
    if(NOT EXISTS ${TILTRI_PREBUILT}/lib${name}.so)
      message(FATAL_ERROR "TILTRI_PREBUILT: ${TILTRI_PREBUILT}/lib${name}.so does not exist")
    endif()
    add_library(${name} SHARED IMPORTED)
    set_target_properties(${name} PROPERTIES IMPORTED_LOCATION ${TILTRI_PREBUILT}/lib${name}.so
      IMPORTED_SONAME lib${name}.so INTERFACE_INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR}/include
      INTERFACE_LINK_LIBRARIES m)
  endforeach()
  set_target_properties(tiltri_core_f32 PROPERTIES INTERFACE_COMPILE_DEFINITIONS TT_SINGLE_PRECISION)
else()
  tiltri_core_library(tiltri_core SHARED)
  tiltri_core_library(tiltri_core_f32 SHARED)
  target_compile_definitions(tiltri_core_f32 PUBLIC TT_SINGLE_PRECISION)
endif()

if(TILTRI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  if(TILTRI_BUILD_EXAMPLES)
    add_subdirectory(../examples/embedded examples/embedded)
  endif()
endif()
