# mesogran slope under arc-length control (Loading/Control = arc-length, issue 19 item 4) on
# a 1 m, 45 degree slope (Q2, 4 cells per height):
# - with Drucker-Prager cohesion softening the gravity factor peaks and falls while the crest
#   moves on; the run ends at Past peak = 2 (the crest at twice its displacement at the peak)
#   with the verdict "limit point" and the peak as failure load; serial and on two ranks the
#   same peak;
# - with Past peak control = displacement the same peak, then the crest's advance to twice its
#   peak displacement;
# - perfectly plastic, the path levels on the plateau that load control finds as its limit
#   (within 0.5 %), verdict "mechanism";
# - arc length under strength reduction, softening with Mohr-Coulomb and Past peak control
#   under load control are refused (exit 2).
set(common --set "Geometry/Height=1" --set "Geometry/Angle=45" --set "Geometry/Crest width=1"
    --set "Geometry/Toe width=0" --set "Geometry/Cells per height=4" --set "Geometry/Degree=2"
    --set "Material/Law=drucker-prager" --set "Material/Friction angle=30.3"
    --set "Material/Dilatancy angle=30.3" --set "Material/Cohesion=58.4e3"
    --set "Material/Density=2650" --set "Material/Young modulus=5e7" --set "Loading/Start=20"
    --set "Loading/Step=5" --set "Loading/Max step=10" --set "Loading/End=400"
    --set "Loading/Min displacement step=1e-5" --set "Loading/Peak drop=0.9"
    --set "Output/Plots=false" --set "Output/Field interval=0")

function(json_of run key var)
  file(READ ${run}/slope_summary.json s)
  string(JSON v GET "${s}" ${key})
  set(${var} ${v} PARENT_SCOPE)
endfunction()

function(ratio_within a b lo hi what)
  execute_process(COMMAND ${CSV_COMPARE} --ratio ${a} ${b} ${lo} ${hi} RESULT_VARIABLE rc
                  OUTPUT_VARIABLE o ERROR_VARIABLE o)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what}: ${a} / ${b} outside [${lo}, ${hi}] (${o})")
  endif()
endfunction()

# The softening law and arc length to twice the peak's crest displacement.
set(softening --set "Material/Softening modulus=2e6" --set "Material/Residual cohesion=20e3"
    --set "Loading/Control=arc-length" --set "Loading/Displacement step=2e-3"
    --set "Loading/Past peak=2")

# Runs the command in ARGN, which writes run; it must exit 0 with the status "completed".
function(run_completed run what)
  file(REMOVE_RECURSE ${run})
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err)
  file(READ ${run}/status status)
  if(NOT rc EQUAL 0 OR NOT status MATCHES "^completed")
    message(FATAL_ERROR "${what}: exit ${rc}, ${status}: ${err}")
  endif()
endfunction()

# ---- Softening: past the peak to twice its crest displacement.
foreach(ranks 1 2)
  set(run ${WORK}/soft_${ranks})
  if(ranks EQUAL 1)
    set(cmd ${MESOGRAN})
  else()
    set(cmd ${MPIEXEC} -n 2 ${MESOGRAN})
  endif()
  run_completed(${run} "softening slope on ${ranks} rank(s)" ${cmd} slope --quiet --out ${run}
                ${common} ${softening})
  json_of(${run} collapse verdict)
  json_of(${run} failure_load failure)
  json_of(${run} peak_load peak)
  json_of(${run} control_displacement_at_peak u_peak)
  json_of(${run} last_converged_load last)
  json_of(${run} why why)
  if(NOT verdict STREQUAL "limit point" OR NOT failure EQUAL peak OR NOT why MATCHES "Past peak")
    message(FATAL_ERROR "${ranks} rank(s): ${verdict}, failure ${failure}, peak ${peak}: ${why}")
  endif()
  ratio_within(${last} ${peak} 0 0.97 "the load at the end against its peak")
  if(NOT peak GREATER 20)
    message(FATAL_ERROR "peak ${peak} not above the first step's 20")
  endif()
  json_of(${run} control_displacement_at_end u_end)
  ratio_within(${u_end} ${u_peak} 2 1e9 "the crest's displacement at the end against the peak's")
  set(peak_${ranks} ${peak})
endforeach()
ratio_within(${peak_2} ${peak_1} 0.999999 1.000001 "the peak on 2 ranks against 1")

# ---- Past peak control = displacement: the same peak (the same steps up to the limit point),
# then the crest's prescribed advance along its motion since the peak to twice its peak
# displacement, the load staying below the peak.
set(run ${WORK}/soft_advance)
run_completed(${run} "softening slope with the crest's advance" ${MESOGRAN} slope --quiet --out
              ${run} ${common} ${softening} --set "Loading/Past peak control=displacement")
json_of(${run} collapse verdict)
json_of(${run} peak_load peak_advance)
json_of(${run} control_point_from_step from)
json_of(${run} control_displacement_at_peak u_peak)
json_of(${run} control_displacement_at_end u_end)
json_of(${run} last_converged_load last)
if(NOT verdict STREQUAL "limit point" OR NOT from GREATER 2)
  message(FATAL_ERROR "crest's advance: ${verdict}, control point from step ${from}")
endif()
ratio_within(${peak_advance} ${peak_1} 0.999999 1.000001 "the peak with the crest's advance")
ratio_within(${u_end} ${u_peak} 2 1e9 "the crest's displacement at the end (crest's advance)")
ratio_within(${last} ${peak_advance} 0 0.97 "the load at the end (crest's advance)")

# ---- Perfectly plastic: the path levels where load control reaches its limit.
foreach(control load arc-length)
  set(run ${WORK}/plastic_${control})
  file(REMOVE_RECURSE ${run})
  execute_process(COMMAND ${MESOGRAN} slope --quiet --out ${run} ${common}
                  --set "Loading/Control=${control}" --set "Loading/Min step=0.01"
                  --set "Loading/Displacement step=1e-2" --set "Loading/Max displacement=1"
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "perfectly plastic slope under ${control} control: exit ${rc}: ${err}")
  endif()
  json_of(${run} collapse verdict_${control})
  json_of(${run} failure_load failure_${control})
endforeach()
if(NOT verdict_load STREQUAL "mechanism" OR NOT verdict_arc-length STREQUAL "mechanism")
  message(FATAL_ERROR "verdicts ${verdict_load} (load), ${verdict_arc-length} (arc length)")
endif()
ratio_within(${failure_arc-length} ${failure_load} 0.995 1.005
             "the arc-length plateau against the load-controlled limit")

# ---- Refusals, before any folder is written.
foreach(case "Loading/Type=strength-reduction|Loading/Control"
             "Material/Law=mohr-coulomb|Material/Softening modulus")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 entry)
  list(GET parts 1 key)
  set(run ${WORK}/refused)
  file(REMOVE_RECURSE ${run})
  execute_process(COMMAND ${MESOGRAN} slope --quiet --out ${run} ${common}
                  --set "Material/Softening modulus=2e6" --set "Loading/Control=arc-length"
                  --set "${entry}" RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "${key}" OR EXISTS ${run})
    message(FATAL_ERROR "${entry}: exit ${rc} (2 expected, naming ${key}): ${err}")
  endif()
endforeach()
set(run ${WORK}/refused)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} slope --quiet --out ${run} ${common}
                --set "Loading/Past peak control=displacement" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "Past peak control" OR EXISTS ${run})
  message(FATAL_ERROR "Past peak control under load control: exit ${rc} (2 expected): ${err}")
endif()
message(STATUS "arc length: softening peak ${peak_1} passed to twice its crest displacement; "
               "plastic plateau ${failure_arc-length} against ${failure_load} by load control")
