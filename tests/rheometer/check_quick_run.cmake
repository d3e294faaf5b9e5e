# Runs bedload_rheometer on the quick preset and checks what it wrote: the grains moved, the
# fluid lost exactly the drag the grains received, and once averaged the mixture momentum
# balance (paper Eq. 12) closes within 5% of the bed shear stress at every depth. Then a second
# run is killed part-way and restarted from its last checkpoint: its outputs, the snapshots of
# the grains with their contact stress and of the force network included, must be identical.
cmake_minimum_required(VERSION 3.25)
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)
file(REMOVE_RECURSE ${WORK_DIR})
set(snapshots --vtk-every 1 --vtk-fields contacts)
execute_process(COMMAND ${RHEOMETER} --preset quick --checkpoint-every 1 ${snapshots}
                        --out ${WORK_DIR}
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bedload_rheometer failed (${rc}):\n${log}")
endif()
foreach(name profiles.csv timeseries.csv summary.json fit.csv)
  if(NOT EXISTS ${WORK_DIR}/${name})
    message(FATAL_ERROR "missing output ${name}")
  endif()
endforeach()
# The time series: one row per period, its mixing length starting at the wall (the paper's
# Li & Sawamoto integral, from z = 0) in every row.
file(STRINGS ${WORK_DIR}/timeseries.csv series)
list(POP_FRONT series header)
if(NOT header STREQUAL "t,transport_rate,shields,mixing_start_over_d")
  message(FATAL_ERROR "timeseries.csv header: ${header}")
endif()
list(LENGTH series rows)
if(rows LESS 400)
  message(FATAL_ERROR "timeseries.csv: ${rows} rows, expected one per 0.01 s of 5 s of flow")
endif()
foreach(row IN LISTS series)
  if(NOT row MATCHES "^[0-9.e+-]+,[0-9.e+-]+,[0-9.e+-]+,0$")
    message(FATAL_ERROR "timeseries.csv row '${row}': expected t,q*,theta,0")
  endif()
endforeach()
file(READ ${WORK_DIR}/summary.json summary)
string(JSON q GET "${summary}" transport_rate)
string(JSON residual GET "${summary}" momentum_balance_max_residual_over_bed_shear_stress)
string(JSON exchange GET "${summary}" drag_impulse_relative_difference)
string(JSON seed GET "${summary}" seed)
message(STATUS "q* = ${q}, max residual / tau_b = ${residual}, drag exchange ${exchange}, seed ${seed}")
# Fails unless \p value is a finite number in [lo, hi] (a NaN is written as null, and fails).
function(require_between what value lo hi)
  if(NOT value MATCHES "^-?[0-9]+(\\.[0-9]*)?([eE][-+]?[0-9]+)?$" OR value LESS lo
     OR value GREATER hi)
    message(FATAL_ERROR "${what} = ${value}, expected a number in [${lo}, ${hi}]")
  endif()
endfunction()
# The quick case (θ ≈ 0.25): the transport laws of the literature (Meyer-Peter & Müller,
# Wong & Parker) give q* = 0.5-1.5 there; an order of magnitude either way is a defect.
require_between("transport rate q*" "${q}" 0.1 10)
# Paper Eq. 12 averaged: the mixture momentum balance closes within 5% of the bed shear stress.
require_between("momentum balance residual / tau_b" "${residual}" 0 0.05)
# The drag the grains received against the drag the fluid lost: equal to round-off.
require_between("drag exchange relative difference" "${exchange}" -1e-12 1e-12)
require_between("seed" "${seed}" 1 1)
# The rheology: both laws fitted on the dense part, with errors, in summary.json and fit.csv.
string(JSON dense GET "${summary}" rheology fits dense_points)
string(JSON mu1 GET "${summary}" rheology fits mu_of_I parameters mu1 value)
string(JSON phi_max GET "${summary}" rheology fits phi_of_I parameters phi_max value)
message(STATUS "${dense} dense points: mu1 = ${mu1}, phi_max = ${phi_max}")
require_between("dense points" "${dense}" 20 100000)
require_between("mu1" "${mu1}" 0.2 0.5)
require_between("phi_max" "${phi_max}" 0.4 0.7)
file(STRINGS ${WORK_DIR}/fit.csv fit_rows)
list(LENGTH fit_rows fit_count)
if(NOT fit_count EQUAL 6)
  message(FATAL_ERROR "fit.csv: expected a header and 5 parameter rows, got:\n${fit_rows}")
endif()
file(STRINGS ${WORK_DIR}/profiles.csv header LIMIT_COUNT 1)
if(NOT header MATCHES "^z,z_over_d,phi,vp_x,uf_x,tau_p_xz,p_p,tau_f_xz,reynolds_xz,gravity_xz,shear_rate,inertial_number,mu,.*,part$")
  message(FATAL_ERROR "profiles.csv header: ${header}")
endif()

# Kill a second run part-way through (by the first run's wall time, so that it works on slow
# machines and under sanitizers too), then restart it from its last checkpoint. The kill must
# land between the first checkpoint and the end: a run that finished, or left no checkpoint,
# is retried with another timeout, and the test fails if none lands.
string(JSON wall GET "${summary}" wall_time)
string(REGEX REPLACE "\\..*" "" wall_seconds "${wall}")
set(killed ${WORK_DIR}-killed)
set(landed FALSE)
foreach(percent 50 70 35 85 20)
  math(EXPR seconds "(${wall_seconds} * ${percent}) / 100 + 1")
  file(REMOVE_RECURSE ${killed})
  execute_process(COMMAND ${RHEOMETER} --preset quick --checkpoint-every 1 ${snapshots}
                          --out ${killed}
                  TIMEOUT ${seconds} RESULT_VARIABLE rc ERROR_QUIET)
  stopped_after_checkpoint(${killed} stopped)
  if(stopped)
    set(landed TRUE)
    message(STATUS "killed after ${seconds} s (${rc})")
    break()
  endif()
endforeach()
if(NOT landed)
  message(FATAL_ERROR "no kill landed between the first checkpoint and the end of the run")
endif()
execute_process(COMMAND ${RHEOMETER} --preset quick --checkpoint-every 1 ${snapshots}
                        --out ${killed} --restart ${killed}/checkpoint.bin
                RESULT_VARIABLE rc ERROR_VARIABLE log)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the restarted run failed (${rc}):\n${log}")
endif()
# The snapshots too: the grains with their stress, the force networks, the collections and
# the fluid column, byte for byte.
file(GLOB written RELATIVE ${WORK_DIR} ${WORK_DIR}/vtk/*)
list(LENGTH written count)
foreach(name vtk/particles.pvd vtk/contacts.pvd vtk/contacts_00003.vtp)
  if(NOT name IN_LIST written)
    message(FATAL_ERROR "snapshots: no ${name} among ${written}")
  endif()
endforeach()
file(STRINGS ${WORK_DIR}/vtk/contacts_00003.vtp network REGEX "Name=\"normal_force\"")
file(STRINGS ${WORK_DIR}/vtk/particles_00003.vtp stress
     REGEX "Name=\"stress\" NumberOfComponents=\"9\"")
if(NOT network OR NOT stress)
  message(FATAL_ERROR "snapshots: the network has no normal_force or the grains no stress")
endif()
same_outputs(${WORK_DIR} ${killed} "the killed and restarted run" ${written} fluid_column.csv)
message(STATUS "killed and restarted run: outputs and ${count} snapshot files identical")
