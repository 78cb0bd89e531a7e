# SIGINT writes a checkpoint and exits with code 3; --resume then finishes the run with a
# timeseries identical to the uninterrupted run's. SCENE: biaxial, tilt or slope (whose
# continuum solve is deterministic too, and whose field record must list the fields written
# before and after the interruption).
file(REMOVE_RECURSE ${WORK})
# SIGINT is sent once the interrupted run has written a quarter of the uninterrupted run's
# timeseries rows, not after a fixed time: on a loaded machine a fixed 1.5 s could land before
# the run had installed its handler (exit 130), or after it had finished.
if(SCENE STREQUAL "slope")
  set(args --quiet --set "Output/Plots=false" --set "Geometry/Cells per height=12"
      --set "Output/Field interval=4")
elseif(SCENE STREQUAL "tilt")
  set(args --quiet --set "Output/Plots=false" --set "Sample/Number of grains=150"
      --set "Tilt/Box width=0.25" --set "Tilt/Box height=0.45" --set "Tilt/Final angle=10" --set "Preparation/Maximum steps=100000"
      # 150 grains do not settle to 1e-5 in that budget; the test is about resume, not the sample
      --set "Preparation/Accept invalid sample=true")
else()
  set(args --quiet --set "Output/Plots=false" --set "Sample/Number of grains=400"
      --set "Loading/Final axial strain=0.1")
endif()
execute_process(COMMAND ${MESOGRAN} ${SCENE} ${args} --out ${WORK}/full RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "uninterrupted run failed: ${rc}")
endif()
file(STRINGS ${WORK}/full/timeseries.csv rows)
list(LENGTH rows n_rows)
math(EXPR target "${n_rows} / 4 + 2")
# The shell starts the run, polls its timeseries every 50 ms and interrupts it at the target.
set(interrupt [=[
"$0" "$@" & pid=$!
while kill -0 $pid 2>/dev/null; do
  if [ -f "$CUT/timeseries.csv" ] && [ "$(wc -l < "$CUT/timeseries.csv")" -ge "$TARGET" ]; then
    kill -INT $pid; break
  fi
  sleep 0.05
done
wait $pid]=])
execute_process(COMMAND ${CMAKE_COMMAND} -E env CUT=${WORK}/cut TARGET=${target}
                        sh -c "${interrupt}" ${MESOGRAN} ${SCENE} ${args} --out ${WORK}/cut
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 3)
  message(FATAL_ERROR "interrupted run should exit 3 (it exited ${rc}): ${err}")
endif()
file(READ ${WORK}/cut/status status)
if(NOT status MATCHES "^interrupted")
  message(FATAL_ERROR "status after SIGINT is '${status}'")
endif()
execute_process(COMMAND ${MESOGRAN} run --quiet --resume ${WORK}/cut RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume failed (${rc}): ${err}")
endif()
file(READ ${WORK}/full/timeseries.csv a)
file(READ ${WORK}/cut/timeseries.csv b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "resumed timeseries differs from the uninterrupted one")
endif()
if(SCENE STREQUAL "slope")
  foreach(run full cut)
    file(READ ${WORK}/${run}/slope.pvd pvd)
    string(REGEX MATCHALL "<DataSet" sets "${pvd}")
    list(LENGTH sets n_${run})
  endforeach()
  if(NOT n_full EQUAL n_cut)
    message(FATAL_ERROR "slope.pvd lists ${n_cut} fields after the resume, ${n_full} uninterrupted")
  endif()
  file(READ ${WORK}/cut/slope_summary.json s1)
  file(READ ${WORK}/full/slope_summary.json s0)
  foreach(k steps cuts last_converged_load first_W2_nonpositive_load)
    string(JSON v1 GET "${s1}" ${k})
    string(JSON v0 GET "${s0}" ${k})
    if(NOT v1 STREQUAL v0)
      message(FATAL_ERROR "summary ${k}: ${v1} resumed, ${v0} uninterrupted")
    endif()
  endforeach()
endif()
message(STATUS "resumed run identical to the uninterrupted one")
