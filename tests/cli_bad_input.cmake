# Bad input must exit non-zero with "file:line: 'key': why", and leave no output folder.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(failures "")

include(${CMAKE_CURRENT_LIST_DIR}/cli_expect.cmake)

function(expect_error name content pattern)
  set(prm ${WORK}/${name}.prm)
  file(WRITE ${prm} "${content}")
  expect_refused(${name} NONZERO "${pattern}" ${WORK}/out_${name}
                 ${MESOGRAN} run ${prm} --quiet --out ${WORK}/out_${name})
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

# The REV reads the Contact and Sample entries: friction is an angle there too.
expect_error(rev_friction_coefficient "set Scene = multiscale\nsubsection REV\n  set Friction = 0.5463\nend\n"
             "rev_friction_coefficient.prm:3: 'REV/Friction': removed: the REV's friction is now 'Friction angle' in degrees")
expect_error(rev_friction_angle "set Scene = multiscale\nsubsection REV\n  set Preset = user\n  set Friction angle = 95\nend\n"
             "rev_friction_angle.prm:4: 'REV/Friction angle': must be below 90 degrees")
expect_error(rev_grains "set Scene = multiscale\nsubsection REV\n  set Number of grains = 10\nend\n"
             "rev_grains.prm:3: 'REV/Number of grains': an REV needs at least 20 grains")
# A biaxial base centre with no node leaves a rigid x mode; Anderson acceleration is for
# steps without displacement or arc-length control.
expect_error(biaxial_odd_cells "set Scene = multiscale\nsubsection Geometry\n  set Cells x = 3\nend\n"
             "biaxial_odd_cells.prm:3: 'Geometry/Cells x': times Degree must be even")
expect_error(anderson_displacement_control "set Scene = multiscale\nsubsection Geometry\n  set Type = slope\nend\nsubsection Loading\n  set Type = gravity-increase\n  set Control = displacement\nend\nsubsection Solver\n  set Anderson depth = 3\nend\n"
             "anderson_displacement_control.prm:10: 'Solver/Anderson depth': is for load steps without displacement or arc-length control")
expect_error(anderson_arc_length "set Scene = multiscale\nsubsection Loading\n  set Control = arc-length\nend\nsubsection Solver\n  set Anderson depth = 3\nend\n"
             "anderson_arc_length.prm:6: 'Solver/Anderson depth': is for load steps without displacement or arc-length control")
# The stabilisation acts in the second-gradient solid of `mesogran localisation` only.
expect_error(stabilisation_multiscale "set Scene = multiscale\nsubsection Solver\n  set Stabilisation = 100\nend\n"
             "stabilisation_multiscale.prm:3: 'Solver/Stabilisation': acts in the second-gradient solid")
expect_error(stabilisation_slope "set Scene = slope\nsubsection Solver\n  set Stabilisation = 100\nend\n"
             "stabilisation_slope.prm:3: 'Solver/Stabilisation': acts in the second-gradient solid")

expect_error(duplicate_key "set Scene = biaxial\nsubsection Sample\n  set Seed = 2\n  set Seed = 3\nend\n"
             "duplicate_key.prm:4: 'Sample/Seed': set twice \\(first on line 3\\)")
expect_error(unknown_subsection "set Scene = biaxial\nsubsection Samples\n  set Seed = 2\nend\n"
             "unknown_subsection.prm:2: 'Samples': unknown subsection 'Samples'")
file(WRITE ${WORK}/four.csv "x,y,r\n0,0,1e-3,7\n")
expect_error(four_columns "set Scene = biaxial\nsubsection Sample\n  set Grain file = ${WORK}/four.csv\nend\n"
             "four.csv:2: more than three columns")
file(WRITE ${WORK}/header.csv "y,x,r\n0,0,1e-3\n")
expect_error(wrong_header "set Scene = biaxial\nsubsection Sample\n  set Grain file = ${WORK}/header.csv\nend\n"
             "header.csv:1: the header names the columns 'y,x,r'")
set(far "x,y,r\n")
foreach(i RANGE 0 29)
  math(EXPR x "${i} * 2")
  string(APPEND far "${x}e-3,0,1e-3\n")
endforeach()
string(APPEND far "1000,0,1e-3\n")
file(WRITE ${WORK}/far.csv "${far}")
expect_error(far_grain "set Scene = biaxial\nsubsection Sample\n  set Grain file = ${WORK}/far.csv\nend\n"
             "far.csv:32: 'Grain file': the grains fill .* the grain on line 32 lies far")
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

# Command-line and folder refusals: exit 2, the message, and nothing written or changed.
function(expect_cmd name pattern)
  execute_process(COMMAND ${MESOGRAN} ${ARGN} RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(NOT rc EQUAL 2)
    set(failures "${failures}\n${name}: exit code ${rc}, expected 2: ${err}")
  elseif(NOT err MATCHES "${pattern}")
    set(failures "${failures}\n${name}: message does not match '${pattern}': ${err}")
  endif()
  set(failures "${failures}" PARENT_SCOPE)
endfunction()
set(small --quiet --set "Output/Plots=false" --set "Sample/Number of grains=400"
    --set "Loading/Final axial strain=0.002" --set "Meso analysis/Enabled=false")
execute_process(COMMAND ${MESOGRAN} run ${small} --out ${WORK}/done RESULT_VARIABLE rc)
file(GLOB_RECURSE done_before ${WORK}/done/*)
file(READ ${WORK}/done/timeseries.csv ts_before)
# An increment of the second-order meso-work that does not fit the snapshot interval is refused
# before anything runs (it was capped silently).
expect_cmd(increment_too_long "'Meso analysis/Increment': is [0-9]+ steps .* does not fit the Interval of 10 steps"
           run --quiet --set "Sample/Number of grains=400" --set "Meso analysis/Interval=10"
           --set "Meso analysis/Increment=1e-3" --out ${WORK}/out_increment)
if(EXISTS ${WORK}/out_increment)
  set(failures "${failures}\nincrement_too_long: an output folder was created")
endif()
expect_cmd(out_not_empty "'--out': is not empty \\(a run that says 'completed'\\)" run ${small} --out ${WORK}/done)
expect_cmd(resume_completed "'--resume': this run is completed" run --quiet --resume ${WORK}/done)
expect_cmd(resume_set_physics "--set: 'Contact/Friction angle': cannot change on --resume"
           run --quiet --resume ${WORK}/done --set "Contact/Friction angle=20")
expect_cmd(overwrite_foreign "not a mesogran run folder" run ${small} --overwrite --out ${WORK})
file(WRITE ${WORK}/bad_sample.h5 "not an HDF5 file")
expect_cmd(bad_sample "bad_sample.h5: '--sample': cannot read the prepared sample"
           run ${small} --sample ${WORK}/bad_sample.h5 --out ${WORK}/out_bad_sample)
expect_cmd(sample_count "'--sample': the sample has 400 grains, the scene 500"
           run ${small} --set "Sample/Number of grains=500" --sample ${WORK}/done/sample.h5 --out ${WORK}/out_sample_count)
expect_cmd(sample_material "'--sample': the sample was prepared with another material .Contact/Young modulus"
           run ${small} --set "Contact/Young modulus=1e9" --sample ${WORK}/done/sample.h5 --out ${WORK}/out_sample_material)
file(GLOB_RECURSE done_after ${WORK}/done/*)
file(READ ${WORK}/done/timeseries.csv ts_after)
file(READ ${WORK}/done/status done_status)
if(NOT done_before STREQUAL done_after OR NOT ts_before STREQUAL ts_after OR NOT done_status STREQUAL "completed\n")
  set(failures "${failures}\nrefusals changed the completed run folder")
endif()
file(MAKE_DIRECTORY ${WORK}/interrupted)
file(WRITE ${WORK}/interrupted/status "interrupted (checkpoint written at step 10)\n")
file(COPY ${WORK}/done/parameters.prm DESTINATION ${WORK}/interrupted)
expect_cmd(resume_no_checkpoint "checkpoint.h5: '--resume': no checkpoint to resume from" run --quiet --resume ${WORK}/interrupted)
file(WRITE ${WORK}/interrupted/checkpoint.h5 "truncated")
expect_cmd(resume_corrupt_checkpoint "checkpoint.h5: '--resume': the checkpoint cannot be read" run --quiet --resume ${WORK}/interrupted)
file(READ ${WORK}/interrupted/status st)
if(NOT st MATCHES "^interrupted")
  set(failures "${failures}\na refused resume changed the status to '${st}'")
endif()
expect_cmd(threads_text "--threads: must be a whole number" run ${small} --threads abc --out ${WORK}/out_threads)
file(WRITE ${WORK}/a_file "")
expect_cmd(out_below_file "a_file is not a folder" run ${small} --out ${WORK}/a_file/run)
# (CMake drops an empty argument: CLI11 then reports the missing value, also exit 2.)
expect_cmd(out_empty "(the output folder name is empty|--out: 1 required)" run ${small} --out "")
expect_cmd(too_many_grains "'Sample/Number of grains': above 50 million" run ${small} --set "Sample/Number of grains=2000000000" --out ${WORK}/out_many)
expect_cmd(too_few_grains "'Sample/Number of grains': a sample needs at least 20" run ${small} --set "Sample/Number of grains=1" --out ${WORK}/out_few)
expect_cmd(denormal "'Time/Local damping': cannot be converted" run ${small} --set "Time/Local damping=1e-320" --out ${WORK}/out_denormal)
foreach(d out_bad_sample out_sample_count out_sample_material out_threads out_many out_few out_denormal)
  if(EXISTS ${WORK}/${d})
    set(failures "${failures}\n${d}: an output folder was created")
  endif()
endforeach()

if(failures)
  message(FATAL_ERROR "bad-input checks failed:${failures}")
endif()
message(STATUS "all bad-input cases rejected with file, line and key")
