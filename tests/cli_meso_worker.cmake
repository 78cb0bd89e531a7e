# The in-situ meso-analysis on its worker thread gives the outputs of the in-line analysis, and
# a run on two threads (the DEM throttled to one while the worker runs) the outputs of a run on
# one: 5,200 grains (two row blocks), the same prepared sample, byte for byte.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(common --quiet --set "Sample/Number of grains=5200" --set "Output/Plots=false"
    --sample ${WORK}/sample.h5)
execute_process(COMMAND ${MESOGRAN} biaxial --out ${WORK}/prep ${common}
                        --set "Loading/Final axial strain=0.002" --set "Meso analysis/Enabled=false"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "preparation failed (${rc}): ${err}")
endif()
foreach(run "inline;true;2" "worker;false;2" "one;false;1")
  list(GET run 0 name)
  list(GET run 1 inline)
  list(GET run 2 threads)
  execute_process(COMMAND ${MESOGRAN} biaxial --out ${WORK}/${name} ${common} --threads ${threads}
                          --set "Loading/Final axial strain=0.004" --set "Meso analysis/In line=${inline}"
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name} failed (${rc}): ${err}")
  endif()
endforeach()
file(STRINGS ${WORK}/inline/meso.csv rows)
list(LENGTH rows n)
if(n LESS 20)
  message(FATAL_ERROR "only ${n} meso.csv rows: too few snapshots to compare")
endif()
foreach(f meso.csv timeseries.csv bursts.csv events.csv meso_lifespans.csv)
  foreach(other worker one)
    execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${WORK}/inline/${f} ${WORK}/${other}/${f}
                    RESULT_VARIABLE diff)
    if(NOT diff EQUAL 0)
      message(FATAL_ERROR "${f}: ${other} differs from the in-line run")
    endif()
  endforeach()
endforeach()
message(STATUS "${n} meso.csv rows: in line = worker = one thread")
