# Example programs: each is also a tutorial, and each is run by CTest when tests are built.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)

function(bedload_add_example name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE bedload_project_options CLI11::CLI11 nlohmann_json::nlohmann_json)
endfunction()

bedload_add_example(binary_collision 01_binary_collision.cpp)
bedload_add_example(settling_grain 02_settling_grain.cpp)
bedload_add_example(open_channel 03_open_channel.cpp)
bedload_add_example(static_bed 04_static_bed.cpp)
bedload_add_example(custom_drag_policy 05_custom_drag_policy.cpp)
bedload_add_example(embed_in_your_simulator 06_embed_in_your_simulator.cpp)
bedload_add_example(bedload_rheometer bedload_rheometer.cpp)
bedload_add_example(bedload_fit bedload_fit.cpp)

if(BEDLOAD_BUILD_TESTS)
  # Each example runs in CTest: once as a user would, and with bad input that must fail cleanly.
  add_test(NAME example_binary_collision COMMAND binary_collision --restitution 0.5 --impact-angle 30)
  set_tests_properties(example_binary_collision PROPERTIES
    PASS_REGULAR_EXPRESSION "\"restitution_normal\": 0\\.49[5-9]|\"restitution_normal\": 0\\.50[0-5]")
  add_test(NAME example_binary_collision_bad_restitution COMMAND binary_collision --restitution 1.5)
  set_tests_properties(example_binary_collision_bad_restitution PROPERTIES WILL_FAIL ON)
  add_test(NAME example_binary_collision_bad_restitution_message COMMAND binary_collision --restitution 1.5)
  set_tests_properties(example_binary_collision_bad_restitution_message PROPERTIES
    PASS_REGULAR_EXPRESSION "parameter 'restitution' = 1.5 is invalid; allowed: \\(0, 1\\]")
  add_test(NAME example_binary_collision_bad_flag COMMAND binary_collision --no-such-flag)
  set_tests_properties(example_binary_collision_bad_flag PROPERTIES WILL_FAIL ON)

  add_test(NAME example_settling_grain COMMAND settling_grain --drag di-felice --phi 0.2)
  set_tests_properties(example_settling_grain PROPERTIES
    PASS_REGULAR_EXPRESSION "\"relative_difference\": -?[0-9.]+e-(0[7-9]|1[0-9])")
  add_test(NAME example_settling_grain_bad_drag COMMAND settling_grain --drag unknown)
  set_tests_properties(example_settling_grain_bad_drag PROPERTIES WILL_FAIL ON)
  add_test(NAME example_settling_grain_bad_phi COMMAND settling_grain --phi 1.0)
  set_tests_properties(example_settling_grain_bad_phi PROPERTIES PASS_REGULAR_EXPRESSION "parameter 'phi' = 1")

  add_test(NAME example_open_channel COMMAND open_channel --mixing-length laminar --depth 0.002 --cells 100)
  set_tests_properties(example_open_channel PROPERTIES PASS_REGULAR_EXPRESSION "^z,u\n0,0\n")
  add_test(NAME example_static_bed COMMAND static_bed --layers 3 --length 6 --width 6 --kernel gaussian)
  set_tests_properties(example_static_bed PROPERTIES PASS_REGULAR_EXPRESSION "settled at t = [0-9.]+ s.*\nz,phi,p_p,tau_p_xz\n")
  # Tutorial 5: both closures move the bed and exchange momentum exactly.
  add_test(NAME example_custom_drag_policy COMMAND custom_drag_policy --duration 0.6)
  set_tests_properties(example_custom_drag_policy PROPERTIES
    PASS_REGULAR_EXPRESSION "\"paper_closure\".*\"transport_rate\": [0-9].*\"user_closure\".*\"transport_rate\": [0-9]")
  add_test(NAME example_custom_drag_policy_bad_exponent COMMAND custom_drag_policy --exponent 20)
  set_tests_properties(example_custom_drag_policy_bad_exponent PROPERTIES
    PASS_REGULAR_EXPRESSION "parameter 'exponent' = 20")
  # Tutorial 6: an outside loop, one CSV row per host step.
  add_test(NAME example_embed_in_your_simulator COMMAND embed_in_your_simulator --steps 3)
  set_tests_properties(example_embed_in_your_simulator PROPERTIES
    PASS_REGULAR_EXPRESSION "^t,slope,transport_rate,shields,bed_surface_over_d,mean_fluid_velocity\n[0-9.]+,0\\.100,-?[0-9.e-]+,[0-9.e-]+,[0-9.]+,[0-9.e-]+\n[0-9.]+,0\\.100,-?[0-9.e-]+,[0-9.e-]+,[0-9.]+,[0-9.e-]+\n[0-9.]+,0\\.100,-?[0-9.e-]+,[0-9.e-]+,[0-9.]+,[0-9.e-]+\n$")
  add_test(NAME example_static_bed_too_steep COMMAND static_bed --slope 0.5)
  set_tests_properties(example_static_bed_too_steep PROPERTIES PASS_REGULAR_EXPRESSION "parameter 'slope' = 0.5")
  add_test(NAME rheometer_quick_run
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_quick_run.cmake)
  set_tests_properties(rheometer_quick_run PROPERTIES TIMEOUT 2400 FIXTURES_SETUP quick_run)
  # The fits and figures of that run: bedload_fit and examples/plot_results.py.
  add_test(NAME bedload_fit_quick_run
    COMMAND ${CMAKE_COMMAND} -DFIT=$<TARGET_FILE:bedload_fit>
            -DQUICK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/fit_check
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_fit.cmake)
  set_tests_properties(bedload_fit_quick_run PROPERTIES FIXTURES_REQUIRED quick_run)
  # Debian's matplotlib is in /usr/bin's python3; look there before any other python3 on PATH.
  find_program(BEDLOAD_PYTHON3 python3 HINTS /usr/bin)
  if(BEDLOAD_PYTHON3)
    add_test(NAME plot_results_quick_run
      COMMAND ${CMAKE_COMMAND} -DFIT=$<TARGET_FILE:bedload_fit> -DPYTHON=${BEDLOAD_PYTHON3}
              -DSCRIPT=${CMAKE_CURRENT_SOURCE_DIR}/plot_results.py
              -DQUICK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick
              -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/plot_check
              -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_plots.cmake)
    set_tests_properties(plot_results_quick_run PROPERTIES FIXTURES_REQUIRED quick_run
      SKIP_REGULAR_EXPRESSION "SKIPPED: ")
  endif()
  add_test(NAME rheometer_robustness
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_robustness
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_robustness.cmake)
  set_tests_properties(rheometer_robustness PROPERTIES TIMEOUT 2400)
  add_test(NAME rheometer_bad_flags
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_bad
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_bad_flags.cmake)
  add_test(NAME example_open_channel_coarse_warning COMMAND open_channel --mixing-length prandtl --cells 50)
  set_tests_properties(example_open_channel_coarse_warning PROPERTIES
    PASS_REGULAR_EXPRESSION "viscous sublayer is not resolved")
  add_test(NAME example_open_channel_bad_cells COMMAND open_channel --cells 1)
  set_tests_properties(example_open_channel_bad_cells PROPERTIES PASS_REGULAR_EXPRESSION "parameter 'cells' = 1")
endif()
