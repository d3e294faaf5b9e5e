# Every bad flag or value must end with a message naming the flag as typed (with its unit where
# it has one), exit status 2 (bad input) and no output.
cmake_minimum_required(VERSION 3.25)
set(cases
  "--preset=nonsense|--preset"
  "--diameter=-0.006|--diameter"
  "--restitution=1.5|--restitution"
  "--friction=-0.4|--friction"
  "--slope=2.0|--slope"
  "--length=1|--length 1 \\(in d\\)"
  "--width=-3|--width -3 \\(in d\\)"
  "--layers=0|--layers"
  "--phi-max=1.2|--phi-max"
  "--water-depth=-3|--water-depth"
  "--dz=2|--dz 2 \\(in d\\)"
  "--coupling-period=0|--coupling-period"
  "--dt=1|--dt"
  "--fluid-dt=0|--fluid-dt"
  "--viscosity=0|--viscosity"
  "--particle-density=800|--particle-density"
  "--duration=0|--duration"
  "--batches=1|--batches"
  "--batches=2.5|--batches"
  "--threads=0|--threads"
  "--threads=two|--threads"
  "--samples-per-period=0|--samples-per-period"
  "--samples-per-period=1.5|--samples-per-period"
  "--diameter=abc|--diameter"
  "--checkpoint-every=-1|--checkpoint-every"
  "--restart=/nonexistent/checkpoint.bin|--restart"
  "--no-such-flag|--no-such-flag"
  "--water-depth=0.5|--water-depth"
  "--dz=0.00001|--dz"
  "--fluid-dt=0.02|--fluid-dt"
  "--coupling-period=1e-6|--fluid-dt=1e-6|--coupling-period"
  "--steps-per-contact=1|--steps-per-contact"
  "--skin=2|--skin"
  "--dt=0.02|--dt"
  "--shear-rate-window=-1|--shear-rate-window"
  "--min-inertial-number=0|--min-inertial-number"
  "--inject-nan-at=-2|--inject-nan-at"
  "--vtk-every=-1|--vtk-every"
  "--duration=0.05|--duration"
  "--steady-window=0|--steady-window"
  "--seed=-1|--seed"
  "--seed=9223372036854775808|--seed"
  "--seed=1e3|--seed"
  "--preset=paper-theta-1|--preset"
  "--preset=maurin2016|--preset"
  "--mixing-phi-max=0|--mixing-phi-max"
  "--mixing-phi-max=-0.64|--mixing-phi-max"
  "--mixing-phi-max=1|--mixing-phi-max"
  "--drag-inertial=-0.44|--drag-inertial"
  "--drag-viscous=-24.4|--drag-viscous"
  "--drag-exponent=-3.1|--drag-exponent"
  "--dt=7e-5|--dt.*steps per contact"
  "--steps-per-contact=4.5|--steps-per-contact"
  "--conventions=gadget|--conventions"
  "--mixing-start=top|--mixing-start"
  "--stiffness-rule=rigid|--stiffness-rule"
  "--floor=roof|--floor"
  "--side-walls=glass|--side-walls"
  "--wall-friction=maybe|--wall-friction"
  "--side-walls=walls|--width=0.9|--width 0.9 \\(in d\\)"
  "--preset=frey2014-exp6|--side-walls=none|--side-walls"
  "--preset=frey2014-exp7|--preset"
  "--fluctuations=lagrangian|--fluctuations"
  "--fluctuations=drw|--fluctuation-lifetime=-0.1|--fluctuation-lifetime"
  "--fluctuations=drw|--fluctuation-normal=0.5|--fluctuation-streamwise"
  "--fluctuation-spanwise=-1|--fluctuation-spanwise"
  "--fluctuation-bed-fraction=1|--fluctuation-bed-fraction"
  "--mobile-grains=-5|--mobile-grains"
  "--mobile-grains=1.5|--mobile-grains"
  "--fluid-velocity-at-grain=mean|--fluid-velocity-at-grain"
  "--deposition=fast|--deposition"
  "--drag-coupling=implicit|--drag-coupling"
  "--grain-class=0:3|--grain-class"
  "--grain-class=-1:3|--grain-class -1:3 \\(diameters in d\\)"
  "--grain-class=1|--grain-class"
  "--grain-class=1:abc|--grain-class"
  "--grain-class=1:2:sideways|--grain-class"
  "--grain-class=1:share=0.6|--grain-class=0.5:share=0.3|--grain-class"
  "--grain-class=1:3|--grain-class=0.05:1|--grain-class"
  "--grain-class=1:3|--mobile-grains=100|--mobile-grains"
  "--grain-class=1:3|--grain-class=0.5:1:top|--dt=3e-5|--dt"
  "--size-distribution=gaussian|--size-distribution"
  "--size-distribution=uniform|--size-min"
  "--size-distribution=uniform|--size-min=0.8|--size-max=0.5|--size-max"
  "--size-distribution=lognormal|--size-min=0.5|--size-max=1.5|--size-sigma"
  "--roughness=-0.001|--roughness -0.001 \\(in d\\)"
  "--lubrication=film|--roughness=-0.002|--roughness -0.002 \\(in d\\)"
  "--lubrication=film|--lubrication-range=0|--lubrication-range"
  "--lubrication=film|--lubrication-range=1.5|--lubrication-range"
  "--lubrication=oil|--lubrication"
  "--lubrication=film|--contact=hertz|--lubrication"
  "--lubrication=film|--viscosity=1e-3|--roughness=1e-5|--dt=1e-6|--dt"
  "--lubrication=stokes|--critical-stokes=0|--critical-stokes"
  "--lubrication=stokes|--stokes-decay=-1|--stokes-decay"
  "--stokes-correlation=gauss|--stokes-correlation"
  "--lubrication=stokes|--restitution=0.04|--restitution"
  "--lubrication=stokes|--contact=hertz|--lubrication"
  "--restitution=0.01|--restitution"
  "--size-distribution=uniform|--size-min=0.1|--size-max=1.5|--size-min"
  "--size-distribution=uniform|--size-min=0.5|--size-max=1.5|--grain-class=1:3|--size-distribution"
  "--shields=5|--shields 5: .*allowed: .0.05.*from the threshold of motion.*to suspension"
  "--shields=0.01|--shields 0.01: "
  "--shields=-1|--shields -1: "
  "--shields=0.3|--water-depth=6|'--water-depth' = 6 .*no --water-depth with --shields"
  "--shields=0.3|--slope=0|--shields 0.3: .*a flow on a slope"
  "--shields=0.06|--slope=0.5|--slope 0.5: .*needs a water depth in \\[1, 1e6\\] d"
  "--shields=0.3|--shields-tolerance=0|--shields-tolerance"
  "--shields=0.3|--shields-window=0.001|--shields-window"
  "--fork=/nonexistent/checkpoint.bin|--fork"
  "--drag=unknown|--drag"
  "--vtk-fields=network|--vtk-fields"
  "--vtk-fields=contacts|--vtk-fields contacts:.*--vtk-every is > 0"
  "--drag=di-felice|--contact=hertz|'--drag' = di-felice .*--contact linear"
  "--kernel=gaussian|--lubrication=film|'--kernel' = gaussian "
  "--mixing-length=laminar|--fluctuations=drw|--fluctuations drw: .*laminar"
  "--kernel=gaussian|--kernel-width=0|--kernel-width"
  "--out=|--out"
  "--out=/etc/passwd/sub|--out")
set(index 0)
foreach(case IN LISTS cases)
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts -1 name)
  list(REMOVE_AT parts -1)
  set(out ${WORK_DIR}/bad_${index})
  file(REMOVE_RECURSE ${out})
  set(out_flag --out ${out})
  if(parts MATCHES "--out")  # the case's own --out
    set(out_flag)
  endif()
  execute_process(COMMAND ${RHEOMETER} ${parts} ${out_flag} RESULT_VARIABLE rc OUTPUT_VARIABLE stdout ERROR_VARIABLE stderr)
  if(NOT rc EQUAL 2)
    message(FATAL_ERROR "'${parts}' ended with ${rc}, not 2 (bad input):\n${stderr}")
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
