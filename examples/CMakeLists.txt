# Example programs: each is also a tutorial, and each is run by CTest when tests are built.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)

function(bedload_add_example name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE bedload_project_options CLI11::CLI11 nlohmann_json::nlohmann_json)
endfunction()
