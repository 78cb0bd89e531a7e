# Shared by the command-line tests: a refused command line.
# expect_refused(NAME EXIT PATTERN FOLDER COMMAND...): COMMAND exits with EXIT (NONZERO: any
# failure), says PATTERN on stderr, and FOLDER does not exist afterwards (nothing written).
# Appends what went wrong to the caller's `failures`.
function(expect_refused name expected pattern folder)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(expected STREQUAL "NONZERO" AND rc EQUAL 0)
    set(failures "${failures}\n${name}: exit code 0")
  elseif(NOT expected STREQUAL "NONZERO" AND NOT rc EQUAL expected)
    set(failures "${failures}\n${name}: exit code ${rc}, expected ${expected}")
  elseif(NOT err MATCHES "${pattern}")
    set(failures "${failures}\n${name}: message does not match '${pattern}': ${err}")
  endif()
  if(EXISTS ${folder})
    set(failures "${failures}\n${name}: an output folder was created")
  endif()
  set(failures "${failures}" PARENT_SCOPE)
endfunction()
