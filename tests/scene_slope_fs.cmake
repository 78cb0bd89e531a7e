# Factor of safety by strength reduction of Griffiths & Lane's (1999) Example 1 slope
# (scenes/slope_strength_reduction.prm, associated flow): within 2 % of the 1.38 of Bishop &
# Morgenstern's charts.
set(run ${WORK}/slope_fs)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} slope ${SCENES}/slope_strength_reduction.prm --quiet
                --out ${run} --set "Output/Plots=false" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "slope failed (${rc}): ${err}")
endif()
file(READ ${run}/slope_summary.json s)
string(JSON fs GET "${s}" last_converged_load)
string(JSON limit GET "${s}" limit_reached)
if(NOT limit OR fs LESS 1.3524 OR fs GREATER 1.4076)
  message(FATAL_ERROR "factor of safety ${fs} (limit ${limit}): not within 2 % of 1.38")
endif()
message(STATUS "factor of safety ${fs}")
