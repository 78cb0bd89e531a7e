# Bad input must exit non-zero with "file:line: 'key': why", and leave no output folder.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(failures "")

function(expect_error name content pattern)
  set(prm ${WORK}/${name}.prm)
  file(WRITE ${prm} "${content}")
  execute_process(COMMAND ${MESOGRAN} run ${prm} --quiet --out ${WORK}/out_${name}
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(rc EQUAL 0)
    set(failures "${failures}\n${name}: exit code 0")
  elseif(NOT err MATCHES "${pattern}")
    set(failures "${failures}\n${name}: message does not match '${pattern}': ${err}")
  endif()
  if(EXISTS ${WORK}/out_${name})
    set(failures "${failures}\n${name}: an output folder was created")
  endif()
  set(failures "${failures}" PARENT_SCOPE)
endfunction()

expect_error(unknown_key "set Scene = biaxial\nsubsection Sample\n  set Radius of grains = 1\nend\n"
             "unknown_key.prm:3: 'Radius of grains'")
expect_error(negative_radius "set Scene = biaxial\nsubsection Sample\n  set Number of grains = 50\n  set Mean radius = -4e-3\nend\n"
             "negative_radius.prm:4: 'Sample/Mean radius': must be > 0")
expect_error(negative_stiffness "set Scene = biaxial\nsubsection Contact\n  set Young modulus = -356e6\nend\n"
             "negative_stiffness.prm:3: 'Contact/Young modulus': must be > 0")
expect_error(missing_value "set Scene = biaxial\nsubsection Sample\n  set Density =\nend\n"
             "missing_value.prm:3: 'Density'")
expect_error(missing_key "subsection Sample\n  set Density = 2600\nend\n"
             "missing_key.prm: .*Scene")
expect_error(zero_box "set Scene = biaxial\nsubsection Sample\n  set Aspect ratio = 0\nend\n"
             "zero_box.prm:3: 'Sample/Aspect ratio': must be > 0")
file(WRITE ${WORK}/overlap.csv "x,y,r\n0,0,1e-3\n1.5e-3,0,1e-3\n")
expect_error(overlap "set Scene = biaxial\nsubsection Sample\n  set Grain file = ${WORK}/overlap.csv\nend\n"
             "overlap.csv:3: 'Grain file': grains on lines 2 and 3 overlap")
file(WRITE ${WORK}/negative.csv "0,0,1e-3\n5e-3,0,-1e-3\n")
expect_error(negative_grain "set Scene = biaxial\nsubsection Sample\n  set Grain file = ${WORK}/negative.csv\nend\n"
             "negative.csv:2: 'r': radius must be positive")
expect_error(unstable "set Scene = biaxial\nsubsection Time\n  set Timestep fraction = 3\nend\n"
             "unstable.prm:3: 'Time/Timestep fraction': above 1 exceeds the stable limit")

expect_error(unknown_scene "# old file\nset Scene = compression\n" "unknown_scene.prm:2: 'Scene': unknown scene type")
# Preparation entries checked at run time, located in the file.
expect_error(friction_up "set Scene = biaxial\nsubsection Preparation\n  set Initial friction angle = 10\n  set Final friction angle = 20\nend\n"
             "friction_up.prm:4: 'Preparation/Final friction angle': must not exceed")
expect_error(tilt_box "set Scene = tilt\nsubsection Tilt\n  set Box width = 0.01\nend\n"
             "tilt_box.prm:3: 'Tilt/Box width': the cloud of this many grains needs a larger box")

# A scene file given to the other scene's subcommand.
file(WRITE ${WORK}/tilt.prm "set Scene = tilt\n")
execute_process(COMMAND ${MESOGRAN} biaxial ${WORK}/tilt.prm --quiet --out ${WORK}/out_mismatch
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "tilt.prm:1: 'Scene': this file describes a 'tilt' scene, not 'biaxial'")
  set(failures "${failures}\nmismatch: ${rc} ${err}")
endif()

# A --set naming an undeclared entry.
execute_process(COMMAND ${MESOGRAN} run --quiet --out ${WORK}/out_set --set "Sample/Colour=red"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "--set: 'Sample/Colour'")
  set(failures "${failures}\nset: ${rc} ${err}")
endif()

if(failures)
  message(FATAL_ERROR "bad-input checks failed:${failures}")
endif()
message(STATUS "all bad-input cases rejected with file, line and key")
