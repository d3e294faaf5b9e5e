# Every bad flag or value must end with a message naming it, a non-zero exit and no output.
cmake_minimum_required(VERSION 3.25)
set(cases
  "--preset=nonsense|preset"
  "--diameter=-0.006|diameter"
  "--restitution=1.5|restitution"
  "--friction=-0.4|friction"
  "--slope=2.0|slope"
  "--length=1|length_x"
  "--layers=0|layers"
  "--phi-max=1.2|phi_max"
  "--water-depth=-3|water_depth"
  "--dz=2|dz"
  "--coupling-period=0|coupling_period"
  "--dt=1|time_step"
  "--fluid-dt=0|fluid_time_step"
  "--viscosity=0|viscosity"
  "--particle-density=800|particle_density"
  "--duration=0|duration"
  "--batches=1|batches"
  "--threads=0|threads"
  "--samples-per-period=0|samples-per-period"
  "--diameter=abc|diameter"
  "--checkpoint-every=-1|checkpoint-every"
  "--restart=/nonexistent/checkpoint.bin|restart"
  "--no-such-flag|no-such-flag"
  "--water-depth=0.5|water_depth"
  "--dz=0.00001|dz"
  "--fluid-dt=0.02|fluid_time_step"
  "--coupling-period=1e-6|--fluid-dt=1e-6|coupling_period"
  "--steps-per-contact=1|steps_per_contact"
  "--skin=2|skin"
  "--dt=0.02|time_step"
  "--shear-rate-window=-1|shear-rate-window"
  "--min-inertial-number=0|min-inertial-number"
  "--inject-nan-at=-2|inject-nan-at"
  "--vtk-every=-1|vtk-every"
  "--duration=0.05|duration"
  "--steady-window=0|steady-window"
  "--seed=-1|seed"
  "--preset=paper-theta-1|preset"
  "--preset=maurin2016|preset"
  "--mixing-phi-max=0|mixing_phi_max"
  "--mixing-phi-max=-0.64|mixing_phi_max"
  "--mixing-phi-max=1|mixing_phi_max"
  "--drag-inertial=-0.44|drag_inertial"
  "--drag-viscous=-24.4|drag_viscous"
  "--drag-exponent=-3.1|drag_exponent"
  "--dt=7e-5|steps per contact"
  "--steps-per-contact=4.5|steps_per_contact"
  "--conventions=gadget|conventions"
  "--mixing-start=top|mixing-start"
  "--stiffness-rule=rigid|stiffness-rule"
  "--floor=roof|floor"
  "--fluid-velocity-at-grain=mean|fluid-velocity-at-grain"
  "--deposition=fast|deposition")
set(index 0)
foreach(case IN LISTS cases)
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts -1 name)
  list(REMOVE_AT parts -1)
  set(out ${WORK_DIR}/bad_${index})
  file(REMOVE_RECURSE ${out})
  execute_process(COMMAND ${RHEOMETER} ${parts} --out ${out} RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
  if(rc EQUAL 0)
    message(FATAL_ERROR "'${parts}' was accepted")
  endif()
  if(NOT "${stderr}${stdout}" MATCHES "${name}")
    message(FATAL_ERROR "'${parts}': the message does not name ${name}:\n${stderr}")
  endif()
  if(EXISTS ${out})
    message(FATAL_ERROR "'${parts}' left output in ${out}")
  endif()
  math(EXPR index "${index} + 1")
endforeach()
list(LENGTH cases n)
message(STATUS "${n} bad inputs refused cleanly")
