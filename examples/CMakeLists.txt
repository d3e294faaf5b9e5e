# Example programs: each is also a tutorial, and each is run by CTest when tests are built.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)

function(bedload_add_example name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE bedload_project_options CLI11::CLI11 nlohmann_json::nlohmann_json)
endfunction()

bedload_add_example(binary_collision 01_binary_collision.cpp)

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
endif()
