# A live run's folder cannot be taken: while a run holds it, --resume, --overwrite and --out
# are refused (exit 2) and the run's files stay as they were; once that process is killed
# (SIGKILL: no clean-up, the status left 'running') the system has released its lock and the
# folder can be resumed.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(failures "")
set(small --quiet --set "Output/Plots=false" --set "Sample/Number of grains=400"
    --set "Meso analysis/Enabled=false")
# A folder left with nothing but its lock (a run that stopped before writing its status) is
# empty for a new run.
file(WRITE ${WORK}/only_lock/lock "")
execute_process(COMMAND ${MESOGRAN} run --check ${small} --out ${WORK}/only_lock RESULT_VARIABLE rc
                ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  set(failures "${failures}\na folder with only its lock is refused: exit ${rc}: ${err}")
endif()
# Long enough to be alive throughout the checks (a few seconds); killed at the end.
# sh's own kill below: /bin/kill is procps', which setup.sh does not install.
# In the background through sh, the command as its arguments ("$0" "$@"), so ${small} is
# passed as it is to the other commands.
execute_process(COMMAND sh -c "exec \"$0\" \"$@\" > ${WORK}/live.log 2>&1 & echo $!"
                        ${MESOGRAN} run ${small} --set "Loading/Final axial strain=0.5"
                        --out ${WORK}/live
                OUTPUT_VARIABLE pid OUTPUT_STRIP_TRAILING_WHITESPACE)
foreach(i RANGE 300)
  if(EXISTS ${WORK}/live/checkpoint.h5)
    break()
  endif()
  execute_process(COMMAND sleep 0.1)
endforeach()
if(NOT EXISTS ${WORK}/live/checkpoint.h5)
  execute_process(COMMAND sh -c "kill -KILL ${pid}")
  file(READ ${WORK}/live.log log)
  message(FATAL_ERROR "the live run wrote no checkpoint in 30 s: ${log}")
endif()
file(READ ${WORK}/live/parameters.prm prm_before)

function(expect_in_use name)
  execute_process(COMMAND ${MESOGRAN} run ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "is in use by a running mesogran process")
    set(failures "${failures}\n${name}: exit ${rc}: ${err}" PARENT_SCOPE)
  endif()
endfunction()
expect_in_use(resume --quiet --resume ${WORK}/live)
expect_in_use(check_resume --check --resume ${WORK}/live)
expect_in_use(overwrite ${small} --overwrite --out ${WORK}/live)
expect_in_use(out ${small} --out ${WORK}/live)

file(READ ${WORK}/live/status status)
file(READ ${WORK}/live/parameters.prm prm_after)
if(NOT status STREQUAL "running\n" OR NOT prm_before STREQUAL prm_after
   OR NOT EXISTS ${WORK}/live/checkpoint.h5)
  set(failures "${failures}\nthe refusals changed the live run's folder (status '${status}')")
endif()
execute_process(COMMAND sh -c "kill -0 ${pid}" RESULT_VARIABLE alive ERROR_QUIET)
if(NOT alive EQUAL 0)
  set(failures "${failures}\nthe live run ended during the checks: too short to test the lock")
endif()

execute_process(COMMAND sh -c "kill -KILL ${pid}")
foreach(i RANGE 100)
  execute_process(COMMAND sh -c "kill -0 ${pid}" RESULT_VARIABLE alive ERROR_QUIET)
  if(NOT alive EQUAL 0)
    break()
  endif()
  execute_process(COMMAND sleep 0.1)
endforeach()
execute_process(COMMAND ${MESOGRAN} run --check --resume ${WORK}/live RESULT_VARIABLE rc
                ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  set(failures "${failures}\nafter SIGKILL the folder cannot be resumed: exit ${rc}: ${err}")
endif()

if(failures)
  message(FATAL_ERROR "folder lock:${failures}")
endif()
