# `mesogran localisation --geometry slope`: SIGINT during the second run of a study writes its
# checkpoint and exits 3 ("interrupted"); --resume with another setup is refused (exit 2,
# naming what differs, the folder's status unchanged); --resume with the same command takes the first run's result from the
# folder, continues the second from its checkpoint and gives the curves of the uninterrupted
# study, value for value; each converged step prints a progress line on stderr, a resumed run's
# numbered on from its checkpoint.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(base localisation --geometry slope --cells 6 --moduli 0 1000 --softening 5e5
         --checkpoint-every 2)
set(args ${base} --arc-length 5e-4)
execute_process(COMMAND ${MESOGRAN} ${args} --fields ${WORK}/full
                RESULT_VARIABLE rc OUTPUT_VARIABLE full ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "uninterrupted study failed (${rc}): ${err}")
endif()
if(NOT err MATCHES "classical_6 step [0-9]+: gravity factor [0-9.]+ g, crest displacement")
  message(FATAL_ERROR "each converged step should print a progress line: ${err}")
endif()
# Interrupted once the second run has written its first checkpoint (polled, not timed: a
# loaded machine must not move the signal before the handler or past the end).
set(interrupt [=[
"$0" "$@" & pid=$!
while kill -0 $pid 2>/dev/null; do
  if [ -f "$CUT/checkpoint/second_gradient_D1000_6/progress" ]; then
    kill -INT $pid; break
  fi
  sleep 0.05
done
wait $pid]=])
execute_process(COMMAND ${CMAKE_COMMAND} -E env CUT=${WORK}/cut
                        sh -c "${interrupt}" ${MESOGRAN} ${args} --fields ${WORK}/cut
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 3)
  message(FATAL_ERROR "interrupted study should exit 3 (it exited ${rc}): ${err}")
endif()
file(READ ${WORK}/cut/status status)
if(NOT status MATCHES "^interrupted")
  message(FATAL_ERROR "status after SIGINT is '${status}'")
endif()
if(NOT EXISTS ${WORK}/cut/checkpoint/classical_6.json OR EXISTS ${WORK}/cut/study.json)
  message(FATAL_ERROR "the first run's result should be kept, the study's JSON not yet written")
endif()
execute_process(COMMAND ${MESOGRAN} ${base} --arc-length 1e-3 --resume ${WORK}/cut
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "arc_length_m")
  message(FATAL_ERROR "a resume with another arc length must be refused, naming it (${rc}): ${err}")
endif()
file(READ ${WORK}/cut/status status)
if(NOT status MATCHES "^interrupted")
  message(FATAL_ERROR "a refused resume must leave the folder as it was; its status is '${status}'")
endif()
execute_process(COMMAND ${MESOGRAN} ${args} --resume ${WORK}/cut
                RESULT_VARIABLE rc OUTPUT_VARIABLE cut ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume failed (${rc}): ${err}")
endif()
file(READ ${WORK}/cut/status status)
if(NOT status MATCHES "^completed")
  message(FATAL_ERROR "status after the resume is '${status}'")
endif()
string(JSON resumed GET "${cut}" runs 1 resumed_at_step)
if(NOT resumed GREATER 0)
  message(FATAL_ERROR "the second run was not resumed from its checkpoint (${resumed})")
endif()
# Its progress lines go on from the checkpoint's step, not from 1.
string(REGEX MATCH "second_gradient_D1000_6 step ([0-9]+):" line "${err}")
math(EXPR next "${resumed} + 1")
if(NOT CMAKE_MATCH_1 EQUAL next)
  message(FATAL_ERROR "the resumed run's first progress line is '${line}', not step ${next}")
endif()
foreach(run 0 1)
  foreach(key gravity_factor crest_displacement_m peak_gravity_factor band_width_m)
    string(JSON a GET "${full}" runs ${run} ${key})
    string(JSON b GET "${cut}" runs ${run} ${key})
    if(NOT a STREQUAL b)
      message(FATAL_ERROR "run ${run}: ${key} differs after the resume:\n${a}\n${b}")
    endif()
  endforeach()
endforeach()
file(READ ${WORK}/full/second_gradient_D1000_6.csv a)
file(READ ${WORK}/cut/second_gradient_D1000_6.csv b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "the resumed run's point field differs from the uninterrupted one's")
endif()
if(EXISTS ${WORK}/cut/checkpoint/second_gradient_D1000_6)
  message(FATAL_ERROR "a finished run's checkpoint should be removed")
endif()
# On 2 ranks the folder is checked by every rank before rank 0 takes it (a rank that looked
# after that found it in use and aborted the study, its status left 'running'): a race, so
# several studies; each must complete, its result the serial one's to rounding.
foreach(k 1 2 3)
  execute_process(COMMAND ${MPIEXEC} -n 2 ${MESOGRAN} ${args} --fields ${WORK}/ranks2_${k}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE two ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "the study on 2 ranks failed (${rc}): ${err}")
  endif()
  file(READ ${WORK}/ranks2_${k}/status status)
  if(NOT status MATCHES "^completed")
    message(FATAL_ERROR "status of the 2-rank study is '${status}'")
  endif()
endforeach()
string(JSON a GET "${full}" runs 1 peak_gravity_factor)
string(JSON b GET "${two}" runs 1 peak_gravity_factor)
# CMake has no floating point: the first 10 characters compared as text
string(SUBSTRING "${a}" 0 10 a_head)
string(SUBSTRING "${b}" 0 10 b_head)
if(NOT a_head STREQUAL b_head)
  message(FATAL_ERROR "the 2-rank study's peak differs from the serial one's: ${a} against ${b}")
endif()
