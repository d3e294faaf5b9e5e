# Example programs: each is also a tutorial, and each is run by CTest when tests are built.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)

function(bedload_add_example name source)
  add_executable(${name} ${source} ${ARGN})
  target_link_libraries(${name} PRIVATE bedload_project_options CLI11::CLI11 nlohmann_json::nlohmann_json)
endfunction()

bedload_add_example(binary_collision 01_binary_collision.cpp)
bedload_add_example(settling_grain 02_settling_grain.cpp)
bedload_add_example(open_channel 03_open_channel.cpp)
bedload_add_example(static_bed 04_static_bed.cpp)
bedload_add_example(custom_drag_policy 05_custom_drag_policy.cpp)
bedload_add_example(embed_in_your_simulator 06_embed_in_your_simulator.cpp)
bedload_add_example(immersed_rebound 07_immersed_rebound.cpp)
# The rheometer's logic, one compiled Simulation per translation unit so that the builds compile
# them side by side; position-independent, as the Python module links it too.
add_library(bedload_rheometer_core OBJECT rheometer_models.cpp rheometer_immersed.cpp
  rheometer_selectable.cpp)
target_link_libraries(bedload_rheometer_core
  PUBLIC bedload_project_options CLI11::CLI11 nlohmann_json::nlohmann_json)
set_target_properties(bedload_rheometer_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
bedload_add_example(bedload_rheometer bedload_rheometer.cpp)
target_link_libraries(bedload_rheometer PRIVATE bedload_rheometer_core)
if(BEDLOAD_USES_MPI)  # started by mpirun or srun, it decomposes the bed over the ranks
  target_sources(bedload_rheometer PRIVATE rheometer_mpi.cpp)
  target_link_libraries(bedload_rheometer PRIVATE bedload::mpi)
  target_compile_definitions(bedload_rheometer PRIVATE BEDLOAD_RHEOMETER_MPI=1)
endif()
bedload_add_example(bedload_fit bedload_fit.cpp)

# The Python module: on when pybind11 and the Python headers are found.
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python_FOUND AND pybind11_FOUND)
  option(BEDLOAD_PYTHON "Build the bedload Python module (pybind11)" ON)
else()
  option(BEDLOAD_PYTHON "Build the bedload Python module (pybind11)" OFF)
endif()
if(BEDLOAD_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "BEDLOAD_PYTHON needs pybind11 (Debian: pybind11-dev python3-dev)")
  endif()
  add_subdirectory(python)
endif()
bedload_add_example(bedload_sweep bedload_sweep.cpp)

if(BEDLOAD_BUILD_TESTS)
  # The examples' shared headers compile on their own, as the library's do (tests/CMakeLists.txt).
  file(GLOB example_headers CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
    ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
  set(example_header_sources)
  foreach(header IN LISTS example_headers)
    string(MAKE_C_IDENTIFIER ${header} stem)
    set(source ${CMAKE_CURRENT_BINARY_DIR}/header_check/${stem}.cpp)
    file(CONFIGURE OUTPUT ${source}
      CONTENT "#include \"${CMAKE_CURRENT_SOURCE_DIR}/${header}\"\n#include \"${CMAKE_CURRENT_SOURCE_DIR}/${header}\"\n")
    list(APPEND example_header_sources ${source})
  endforeach()
  add_library(bedload_example_header_check OBJECT ${example_header_sources})
  target_link_libraries(bedload_example_header_check
    PRIVATE bedload_project_options CLI11::CLI11 nlohmann_json::nlohmann_json)
  set_target_properties(bedload_example_header_check PROPERTIES EXCLUDE_FROM_ALL ON)
  add_test(NAME example_headers_compile_alone
    COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target bedload_example_header_check)

  # Each example runs in CTest: once as a user would, with a physical check of what it printed,
  # and with bad input, which must end with a message naming it and a non-zero exit status (2
  # for a parameter the library refuses).
  bedload_check_run(example_binary_collision
    COMMAND $<TARGET_FILE:binary_collision> --restitution 0.5 --impact-angle 30
    BOUNDS "restitution_normal:0.495:0.505")
  bedload_check_run(example_binary_collision_bad_restitution
    COMMAND $<TARGET_FILE:binary_collision> --restitution 1.5 EXIT 2
    MATCH "parameter 'restitution' = 1.5 is invalid. allowed: \\(0, 1\\]")
  bedload_check_run(example_binary_collision_bad_flag
    COMMAND $<TARGET_FILE:binary_collision> --no-such-flag EXIT nonzero MATCH "--no-such-flag")

  # The settled speed agrees with the closure's force balance to 1e-6 (tests/drag says why).
  bedload_check_run(example_settling_grain
    COMMAND $<TARGET_FILE:settling_grain> --drag di-felice --phi 0.2
    BOUNDS "relative_difference:-1e-6:1e-6")
  bedload_check_run(example_settling_grain_bad_drag
    COMMAND $<TARGET_FILE:settling_grain> --drag unknown EXIT nonzero MATCH "--drag.*unknown")
  bedload_check_run(example_settling_grain_bad_phi
    COMMAND $<TARGET_FILE:settling_grain> --phi 1.0 EXIT 2 MATCH "parameter 'phi' = 1")

  # The laminar column against the half-Poiseuille profile: the scheme is second order, so at
  # 100 cells the difference is of order (1/100)^2 / 4 of the surface velocity.
  bedload_check_run(example_open_channel
    COMMAND $<TARGET_FILE:open_channel> --mixing-length laminar --depth 0.002 --cells 100
    BOUNDS "max_relative_difference:0:1e-4" MATCH "^z,u\n0,0\n")
  bedload_check_run(example_open_channel_coarse_warning
    COMMAND $<TARGET_FILE:open_channel> --mixing-length prandtl --cells 50
    MATCH "viscous sublayer is not resolved")
  bedload_check_run(example_open_channel_bad_cells
    COMMAND $<TARGET_FILE:open_channel> --cells 1 EXIT 2 MATCH "parameter 'cells' = 1")

  # A bed at rest carries on each plane the weight of the grains above it: with the step kernel
  # only the bed's residual motion separates the two (1e-6 measured, 1e-4 allowed); the
  # Gaussian kernel smooths the layered packing over its width (6% measured, 10% allowed).
  bedload_check_run(example_static_bed
    COMMAND $<TARGET_FILE:static_bed> --layers 5 --length 6 --width 6 --kernel slab
    BOUNDS "max_relative_difference:0:1e-4" MATCH "^z,phi,p_p,tau_p_xz\n")
  bedload_check_run(example_static_bed_gaussian
    COMMAND $<TARGET_FILE:static_bed> --layers 5 --length 6 --width 6 --kernel gaussian
    BOUNDS "max_relative_difference:0:0.1")
  bedload_check_run(example_static_bed_too_steep
    COMMAND $<TARGET_FILE:static_bed> --slope 0.5 EXIT 2 MATCH "parameter 'slope' = 0.5")

  # Tutorial 5: both closures move the bed and exchange momentum exactly.
  bedload_check_run(example_custom_drag_policy
    COMMAND $<TARGET_FILE:custom_drag_policy> --duration 0.6
    BOUNDS "transport_rate:1e-4:1#drag_impulse_relative_difference:-1e-12:1e-12")
  bedload_check_run(example_custom_drag_policy_bad_exponent
    COMMAND $<TARGET_FILE:custom_drag_policy> --exponent 20 EXIT 2 MATCH "parameter 'exponent' = 20")

  # Tutorial 6: an outside loop, one CSV row per host step. From rest the flow spins up: the
  # fluid velocity and the Shields number rise at every step; the bed, still at first (its
  # grains' jiggle is below 1e-4 in q*), moves by the last step.
  bedload_check_run(example_embed_in_your_simulator
    COMMAND $<TARGET_FILE:embed_in_your_simulator> --steps 12
    MATCH "^t,slope,transport_rate,shields,bed_surface_over_d,mean_fluid_velocity\n"
    COLUMNS "slope:0.1:0.1#transport_rate:-1e-4:#bed_surface_over_d:3:4"
    LAST "transport_rate:0.01:"
    INCREASING "t#shields#mean_fluid_velocity")
  # Tutorial 7: the rebound through a viscous film against lubrication theory, from no rebound
  # (St < St_c = 8.3 here) to the dry restitution. At a fiftieth of the time to cross the
  # roughness the film's discretisation and the dry collision's spread stay below 2e-3
  # (tests/contact/test_lubrication.cpp; 9e-4 measured).
  bedload_check_run(example_immersed_rebound
    COMMAND $<TARGET_FILE:immersed_rebound> --target wall --restitution 0.9 --points 12
            --film-resolution 0.02
    MATCH "^stokes,pair_stokes,viscosity,restitution,"
    COLUMNS "difference:-2e-3:2e-3#restitution:0:0.9"
    LAST "restitution_over_dry:0.99:1.0"
    INCREASING "stokes")
  # The Stokes-number restitution, exp(-35/St): within 0.15% of e_dry f(St) measured (48
  # calibrated dampings interpolated; tests/contact/test_lubrication.cpp allows 0.5%).
  bedload_check_run(example_immersed_rebound_stokes
    COMMAND $<TARGET_FILE:immersed_rebound> --model stokes --target grain --restitution 0.5
            --points 12
    COLUMNS "difference:-3e-3:3e-3#restitution:0:0.5"
    LAST "restitution_over_dry:0.98:1.0")
  bedload_check_run(example_immersed_rebound_bad_stokes
    COMMAND $<TARGET_FILE:immersed_rebound> --model stokes --stokes-decay 0 EXIT 2
    MATCH "--stokes-decay: .*parameter 'stokes_decay' = 0 is invalid")
  bedload_check_run(example_immersed_rebound_bad_roughness
    COMMAND $<TARGET_FILE:immersed_rebound> --roughness -1e-3 EXIT 2
    MATCH "--roughness: .*parameter 'roughness' = -0.001 is invalid")
  bedload_check_run(example_immersed_rebound_bad_range
    COMMAND $<TARGET_FILE:immersed_rebound> --lubrication-range 2 EXIT 2
    MATCH "--lubrication-range: .*parameter 'lubrication_range' = 2 is invalid")
  add_test(NAME rheometer_quick_run
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_quick_run.cmake)
  set_tests_properties(rheometer_quick_run PROPERTIES TIMEOUT 2400 FIXTURES_SETUP quick_run)
  # An independent run of the quick case (another seed), for the combined fits.
  bedload_check_run(rheometer_quick_run_seed_2
    COMMAND $<TARGET_FILE:bedload_rheometer> --preset quick --seed 2
            --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick_seed_2
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick_seed_2
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick_seed_2/summary.json
    BOUNDS "transport_rate:0.1:10#seed:2:2")
  set_tests_properties(rheometer_quick_run_seed_2 PROPERTIES FIXTURES_SETUP quick_run)
  # The lubricated law in a coupled run: it runs, and the summary records the film it used.
  bedload_check_run(rheometer_lubricated_run
    COMMAND $<TARGET_FILE:bedload_rheometer> --preset quick --lubrication film --roughness 2e-3
            --spinup 0.3 --duration 0.3 --batches 2 --max-steady-wait 0
            --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_lubricated
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_lubricated
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_lubricated/summary.json
    BOUNDS "lubrication_roughness:1.19e-5:1.21e-5#lubrication_range:0.1:0.1#transport_rate:0:10")
  # The fits and figures of that run: bedload_fit and examples/plot_results.py.
  add_test(NAME bedload_fit_quick_run
    COMMAND ${CMAKE_COMMAND} -DFIT=$<TARGET_FILE:bedload_fit>
            -DQUICK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick
            -DQUICK_DIR_2=${CMAKE_CURRENT_BINARY_DIR}/rheometer_quick_seed_2
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/fit_check
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_fit.cmake)
  set_tests_properties(bedload_fit_quick_run PROPERTIES FIXTURES_REQUIRED quick_run)
  add_test(NAME bedload_fit_reads_any_slab_size
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DFIT=$<TARGET_FILE:bedload_fit> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/fit_spacing
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_fit_spacing.cmake)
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
  # The Yade conventions on the r2d6s2 preset (shrunk to a few seconds): summary.json records
  # every convention the switch set, and the time step of 5.6 steps per contact.
  bedload_check_run(rheometer_yade_conventions
    COMMAND $<TARGET_FILE:bedload_rheometer> --preset maurin2016-r2d6s2 --conventions yade
            --length 6 --width 6 --layers 3 --water-depth 5 --spinup 0.05 --duration 0.1
            --batches 2 --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_yade
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_yade
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_yade/summary.json
    MATCH "\"conventions\": \"yade\".*\"deposition\": \"yade\".*\"drag_coupling\": \"yade\".*\"drag_inertial\": 0.44,.*\"floor\": \"wall-half-mass\".*\"fluid_velocity_at_grain\": \"cell\".*\"mixing_phi_max\": 0.64,.*\"mixing_start\": \"above-packed\".*\"phi_max\": 0.61,.*\"steps_per_contact\": 5.6,.*\"stiffness_rule\": \"grains-in-series\""
    BOUNDS "slope:0.05:0.05#seed:3:3")
  # A flume preset shrunk to 20 d and a fraction of a second: the side walls, the fluctuations
  # (drawn), the grains counted as N l_x/d (7.08 x 20 = 141), the rate in grains per second; with
  # the Yade conventions, the walls' m/2 damping and the flume's own phi_max.
  bedload_check_run(rheometer_flume_preset
    COMMAND $<TARGET_FILE:bedload_rheometer> --preset frey2014-exp6 --length 20 --spinup 0.05
            --duration 0.1 --batches 2 --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume/summary.json
    MATCH "\"fluctuations\": \{.*\"draws\": [1-9].*\"mobile_grains\": 141,.*\"fluctuations\": \"drw\".*\"phi_max\": 0.51,.*\"side_walls\": \"walls\".*\"transport_rate_grains_per_second\""
    BOUNDS "length_y:0.0065:0.0065#free_surface_height:0.0529999:0.0530001")
  bedload_check_run(rheometer_flume_yade_conventions
    COMMAND $<TARGET_FILE:bedload_rheometer> --preset frey2014-exp14 --conventions yade
            --length 20 --spinup 0.05 --duration 0.1 --batches 2
            --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume_yade
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume_yade
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume_yade/summary.json
    MATCH "\"mobile_grains\": 147,.*\"mixing_phi_max\": 0.51,.*\"side_walls\": \"walls-half-mass\".*\"wall_friction\": \"yade\""
    BOUNDS "free_surface_height:0.0569999:0.0570001")
  # The comparison with Frey's measurements, where Debian's yade package has installed them.
  set(frey_data "/usr/share/doc/yade/examples/FluidCouplingVANS1D/validations/DEMCoupling/Maurinetal2015/expData")
  if(BEDLOAD_PYTHON3 AND EXISTS "${frey_data}/Frey2014_EXP6.py")
    bedload_check_run(plot_frey2014_flume_run
      COMMAND ${BEDLOAD_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/plot_frey2014.py
              6=${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume
              --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_flume/frey2014.png
      MATCH "EXP6: q. = .*over 86 measured heights.*wrote")
    set_tests_properties(plot_frey2014_flume_run PROPERTIES DEPENDS rheometer_flume_preset)
  endif()
  # Hertz-Mindlin contacts through the same rheometer (--contact hertz, a Simulation of
  # bedload::HertzMindlinModel): the grains move and summary.json records the law and its
  # modulus, resolved from the rigid-grain rule.
  bedload_check_run(rheometer_hertz
    COMMAND $<TARGET_FILE:bedload_rheometer> --contact hertz --spinup 0.5 --duration 1
            --batches 2 --max-steady-wait 0 --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_hertz
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_hertz
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_hertz/summary.json
    MATCH "\"contact\": \"hertz\".*\"effective_modulus\": [0-9]"
    BOUNDS "transport_rate:0.05:10#effective_modulus:1e6:1e10")
  # Runs a user can trust and repeat: unwritable outputs, restarts that check their flags,
  # SIGTERM, --overwrite, the version and the command line in the outputs.
  add_test(NAME rheometer_trust
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DFIT=$<TARGET_FILE:bedload_fit> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_trust
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_trust.cmake)
  set_tests_properties(rheometer_trust PROPERTIES TIMEOUT 2400)
  add_test(NAME rheometer_bidisperse_segregation
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_bidisperse
            -DPYTHON=${BEDLOAD_PYTHON3} -DPLOT=${PROJECT_SOURCE_DIR}/examples/plot_results.py
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_segregation.cmake)
  add_test(NAME rheometer_bad_flags
    COMMAND ${CMAKE_COMMAND} -DRHEOMETER=$<TARGET_FILE:bedload_rheometer>
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/rheometer_bad
            -P ${PROJECT_SOURCE_DIR}/tests/rheometer/check_bad_flags.cmake)

  # A target Shields number: the search ends within its tolerance, summary.json records the
  # requested and the measured theta (the average after the search, over a short run, within
  # 15% of the wanted 0.35).
  bedload_check_run(rheometer_target_shields
    COMMAND $<TARGET_FILE:bedload_rheometer> --shields 0.35 --shields-window 0.5
            --shields-tolerance 0.05 --spinup 0.5 --duration 1 --batches 2 --max-steady-wait 0
            --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_shields
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_shields
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_shields/summary.json
    MATCH "\"shields\": 0.[2-4].*\"converged\": true"
    BOUNDS "shields_requested:0.35:0.35#shields:0.2975:0.4025#water_depth_over_d:4.5:12")

  # The drag, mixing length and kernel chosen at run time (bedload::SelectableModel): the run
  # moves grains and summary.json records the three.
  bedload_check_run(rheometer_selectable_policies
    COMMAND $<TARGET_FILE:bedload_rheometer> --drag di-felice --mixing-length prandtl
            --kernel gaussian --spinup 0.3 --duration 0.3 --batches 2 --max-steady-wait 0
            --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_selectable
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_selectable
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_selectable/summary.json
    MATCH "\"drag\": \"di-felice\".*\"kernel\": \"gaussian\".*\"mixing_length\": \"prandtl\""
    BOUNDS "transport_rate:0.01:10")
  # Snapshots for ParaView: the collection lists every .vtp with its flow time
  # (tests/io/test_vtk.cpp reads the files back).
  bedload_check_run(rheometer_vtk_snapshots
    COMMAND $<TARGET_FILE:bedload_rheometer> --spinup 0.3 --duration 0.3 --batches 2
            --max-steady-wait 0 --vtk-every 0.25 --out ${CMAKE_CURRENT_BINARY_DIR}/rheometer_vtk
    CLEAN ${CMAKE_CURRENT_BINARY_DIR}/rheometer_vtk
    FILE ${CMAKE_CURRENT_BINARY_DIR}/rheometer_vtk/vtk/particles.pvd
    MATCH "timestep=\"0.0099[0-9]*\" .*file=\"particles_00000.vtp\".*timestep=\"0.25[0-9]*\" .*file=\"particles_00001.vtp\".*file=\"particles_00002.vtp\"")

  # bedload_sweep: a three-case study (tests/sweep/plan.json) on two workers, skipped when
  # finished, collected, plotted; then killed and resumed to the same bits.
  if(BEDLOAD_PYTHON3)
    add_test(NAME sweep_run
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/sweep/check_sweep.sh run $<TARGET_FILE:bedload_sweep>
              $<TARGET_FILE:bedload_rheometer> ${PROJECT_SOURCE_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/sweep_run)
    set_tests_properties(sweep_run PROPERTIES FIXTURES_SETUP sweep_reference TIMEOUT 900)
    add_test(NAME sweep_resume_after_kill
      COMMAND bash ${PROJECT_SOURCE_DIR}/tests/sweep/check_sweep.sh resume
              $<TARGET_FILE:bedload_sweep> $<TARGET_FILE:bedload_rheometer> ${PROJECT_SOURCE_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/sweep_resume ${CMAKE_CURRENT_BINARY_DIR}/sweep_run)
    set_tests_properties(sweep_resume_after_kill PROPERTIES FIXTURES_REQUIRED sweep_reference
      TIMEOUT 900)
  endif()
  # Manifests refused before anything runs, naming the case and the key.
  foreach(bad IN ITEMS unknown_key:unknown.key.'shield'
                       out_of_range:case.0.*--shields.5.*allowed
                       same_directory:would.both.write.to
                       unknown_fork:'nowhere'.is.no.case
                       bad_grid:grid.key.'seed'..a.list)
    string(REPLACE ":" ";" pair ${bad})
    list(GET pair 0 name)
    list(GET pair 1 pattern)
    bedload_check_run(sweep_bad_${name}
      COMMAND $<TARGET_FILE:bedload_sweep> ${PROJECT_SOURCE_DIR}/tests/sweep/bad_${name}.json
              --list
      EXIT 2 MATCH "${pattern}")
  endforeach()
endif()
