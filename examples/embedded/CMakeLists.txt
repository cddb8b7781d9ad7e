# The host flight loop, built against the float (flight) and double core, run as tests.
foreach(variant "" "_f32")
  add_executable(flight_loop${variant} flight_loop.c)
  target_link_libraries(flight_loop${variant} PRIVATE tiltri_core${variant})
  target_compile_options(flight_loop${variant} PRIVATE ${TILTRI_WARNINGS})
  add_test(NAME example_flight_loop${variant} COMMAND flight_loop${variant})
endforeach()
