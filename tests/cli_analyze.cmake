# mesogran analyze DIR re-analyses the states a run saved (Meso analysis/Save states) and gets
# the in-situ results exactly: meso.csv, bursts.csv, the map and lifespan summaries. A run
# without saved states is refused with the key to set, and exit code 2.
set(run ${WORK}/analyze_run)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} biaxial ${SCENES}/biaxial_dense_small.prm --quiet --out ${run}
                --sample ${SAMPLE} --set "Output/Plots=false" --set "Loading/Final axial strain=0.004"
                --set "Meso analysis/Save states=1" --set "Meso analysis/Map from=0.001"
                --set "Meso analysis/Lifespan at=0.001"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "run failed (${rc}): ${err}")
endif()
execute_process(COMMAND ${MESOGRAN} analyze ${run} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "analysed [0-9]+ saved snapshots")
  message(FATAL_ERROR "analyze failed (${rc}): ${err}")
endif()
foreach(f meso.csv bursts.csv bursts_summary.json meso_map.json meso_lifespans.csv)
  file(READ ${run}/${f} a)
  file(READ ${run}/analysis/${f} b)
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "${f}: offline and in-situ results differ")
  endif()
endforeach()
file(STRINGS ${run}/meso.csv rows)
list(LENGTH rows n)
message(STATUS "offline = in situ for ${n} rows of meso.csv and the burst, map and lifespan files")
# No saved states: a clear error naming the key.
file(REMOVE_RECURSE ${run}/meso_states)
execute_process(COMMAND ${MESOGRAN} analyze ${run} --out ${WORK}/analyze_none
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "Meso analysis/Save states")
  message(FATAL_ERROR "analyze without states should fail with code 2 naming the key: ${rc} ${err}")
endif()
