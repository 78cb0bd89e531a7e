# A preparation that runs out of its step budget before equilibrium is not the experiment the
# scene describes: exit 6 and "failed: preparation ..." (not "completed"); accepted explicitly,
# the run goes on and summary.json says "valid": false with the reason.
file(REMOVE_RECURSE ${WORK})
set(args --quiet --set "Output/Plots=false" --set "Sample/Number of grains=400"
    --set "Loading/Final axial strain=0.002" --set "Meso analysis/Enabled=false"
    --set "Preparation/Maximum steps=20000")
execute_process(COMMAND ${MESOGRAN} biaxial ${args} --out ${WORK}/refused RESULT_VARIABLE rc ERROR_VARIABLE err)
file(READ ${WORK}/refused/status status)
if(NOT rc EQUAL 6 OR NOT status MATCHES "^failed: preparation stopped before its targets; its budget of 20000 steps ran out")
  message(FATAL_ERROR "budget run out: exit ${rc}, status '${status}': ${err}")
endif()
execute_process(COMMAND ${MESOGRAN} biaxial ${args} --set "Preparation/Accept invalid sample=true"
                --out ${WORK}/accepted RESULT_VARIABLE rc ERROR_VARIABLE err)
file(READ ${WORK}/accepted/summary.json json)
string(JSON valid GET "${json}" valid)
string(JSON why GET "${json}" invalid_reasons 0)
string(JSON commit GET "${json}" build commit)
if(NOT rc EQUAL 0 OR NOT valid STREQUAL "OFF" OR NOT why MATCHES "budget of 20000 steps")
  message(FATAL_ERROR "accepted invalid sample: exit ${rc}, valid '${valid}', reasons '${why}': ${err}")
endif()
file(READ ${WORK}/accepted/parameters.prm prm)
if(NOT prm MATCHES "^# written by mesogran [0-9.]+, commit ${commit}")
  message(FATAL_ERROR "parameters.prm does not record the build")
endif()
message(STATUS "refused with exit 6; accepted: valid false (${why}), build ${commit}")
