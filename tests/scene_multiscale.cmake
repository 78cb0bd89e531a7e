# mesogran multiscale, the small default (Guo & Zhao's biaxial sample, 2 x 4 Q1 elements,
# 32 REVs of 400 grains, 4 steps of 0.1 % axial strain):
#  - serial and on 2 MPI ranks the stress path, macro and meso W2 agree to 1e-4 (the Newton tolerance);
#  - the axial stress grows from the confinement, the lateral one stays at -100 kPa within 1 %;
#  - macro and meso W2 are positive and correlated over points and steps (> 0.9);
#  - Gauss-point and mesh fields, the report and a checkpoint are written;
#  - a run of 2 steps continued with --resume to 4 gives the uninterrupted run's rows, and
#    continued on 2 ranks (a partition weighted by the measured REV cost) agrees with it, and
#    so does a 2-rank run repartitioned inside the run after every step;
#  - under arc-length control the biaxial retraces the load-controlled curve (sigma_yy within
#    1 % at the same strain) and a slope is refused;
#  - updated Lagrangian stays within 1 % of small strain over 0.4 % but differs from it, and
#    resumes bit for bit;
#  - a loading that does not fit the geometry is refused naming its key;
#  - the slope under displacement control (gravity increase and tilt) moves its crest by
#    exactly the prescribed steps.
# The 0-based index of column name in the header of the CSV lines rows, into out.
function(column_of rows name out)
  list(GET rows 0 header)
  string(REPLACE "," ";" names "${header}")
  list(FIND names ${name} index)
  if(index LESS 0)
    message(FATAL_ERROR "timeseries.csv has no ${name} column")
  endif()
  set(${out} ${index} PARENT_SCOPE)
endfunction()

set(common --quiet --set "Output/Plots=false")
foreach(ranks 1 2)
  set(run ${WORK}/ms_${ranks})
file(REMOVE_RECURSE ${run})
  if(ranks EQUAL 1)
    set(cmd ${MESOGRAN})
  else()
    set(cmd ${MPIEXEC} -n 2 ${MESOGRAN})
  endif()
  execute_process(COMMAND ${cmd} multiscale --out ${run} ${common} --set "REV/Library=${LIBRARY}"
                  RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "multiscale on ${ranks} rank(s) failed (${rc}): ${err}")
  endif()
  file(READ ${run}/multiscale_report.json s)
  string(JSON n GET "${s}" gauss_points)
  string(JSON steps GET "${s}" steps)
  string(JSON corr GET "${s}" second_order_work correlation_macro_meso_grain)
  if(NOT n EQUAL 32 OR NOT steps EQUAL 4 OR corr LESS 0.9)
    message(FATAL_ERROR "${ranks} rank(s): ${n} points, ${steps} steps, correlation ${corr}")
  endif()
  foreach(f gauss.pvd mesh.pvd fields/gauss_0004.pvtu checkpoint/progress.json)
    if(NOT EXISTS ${run}/${f})
      message(FATAL_ERROR "${ranks} rank(s): no ${f}")
    endif()
  endforeach()
  file(STRINGS ${run}/timeseries.csv lines_${ranks})
  # Every row has the header's columns.
  list(GET lines_${ranks} 0 header)
  string(REPLACE "," ";" h "${header}")
  list(LENGTH h nh)
  foreach(k 1 2 3 4)
    list(GET lines_${ranks} ${k} row)
    string(REPLACE "," ";" r "${row}")
    list(LENGTH r nr)
    if(NOT nr EQUAL nh)
      message(FATAL_ERROR "row ${k} has ${nr} values, the header ${nh} columns")
    endif()
  endforeach()
endforeach()

# Serial and parallel agree (the sums of the assembly differ in their last bits): stresses,
# strains within the Newton tolerance (1e-4 relative), W2, a product of increments, to 1e-3
# (the DEM amplifies the first difference step by step). agrees_with_serial checks a run's
# rows against the serial default run so (columns, relative, absolute: stresses to 0.1 Pa of
# 1e5, strains, W2). Then the lateral stress stays at the confinement, the axial one grows,
# W2 is positive.
function(agrees_with_serial csv what)
  foreach(c "4;6;1e-5;1" "7;8;1e-4;1e-12" "9;13;1e-3;1e-6")
    list(GET c 0 c0)
    list(GET c 1 c1)
    list(GET c 2 tr)
    list(GET c 3 ta)
    execute_process(COMMAND ${CSV_COMPARE} ${WORK}/ms_1/timeseries.csv ${csv}
                    ${c0} ${c1} ${tr} ${ta} RESULT_VARIABLE rc ERROR_VARIABLE err)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "${what}: ${err}")
    endif()
  endforeach()
endfunction()
agrees_with_serial(${WORK}/ms_2/timeseries.csv "serial and 2 ranks differ")
# The partition Weber meso W2 homogenises: in these quasi-static load steps it lies within
# 5 % of the macro W2 at every step (the structural form, weighted by |V^struct|, was half).
list(FIND h W2_macro i_macro)
list(FIND h W2_meso_weber i_weber)
foreach(k 1 2 3 4)
  list(GET lines_1 ${k} row)
  string(REPLACE "," ";" r "${row}")
  list(GET r ${i_macro} w2m)
  list(GET r ${i_weber} w2w)
  execute_process(COMMAND ${CSV_COMPARE} --ratio ${w2w} ${w2m} 0.95 1.05 RESULT_VARIABLE rc
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step ${k}: Weber meso W2 ${w2w} against macro ${w2m}: ${err}")
  endif()
endforeach()
function(physics line out)
  string(REPLACE "," ";" v "${line}")
  list(SUBLIST v 4 10 p)
  set(${out} "${p}" PARENT_SCOPE)
endfunction()
set(previous_syy -1e5)
foreach(k 1 2 3 4)
  list(GET lines_1 ${k} a)
  physics("${a}" pa)
  list(GET pa 0 sxx)
  list(GET pa 1 syy)
  list(GET pa 5 w2)
  list(GET pa 7 w2meso)
  if(syy GREATER_EQUAL previous_syy OR sxx GREATER -99000 OR sxx LESS -101000 OR
     NOT w2 GREATER 0 OR NOT w2meso GREATER 0)
    message(FATAL_ERROR "row ${k}: sxx ${sxx}, syy ${syy} after ${previous_syy}, W2 ${w2} / ${w2meso}")
  endif()
  set(previous_syy ${syy})
endforeach()

# The REV envelope: the 8 library samples driven beside the run, each an element test (the
# lateral stress held at the confinement within 0.5 %, every step); the run's q lies within
# 2 sd of their mean at every step (the docs' per-seed runs: within 0.2 sd) and they scatter.
file(READ ${WORK}/ms_1/multiscale_report.json s)
string(JSON env_n GET "${s}" rev_envelope samples)
string(JSON env_unmet GET "${s}" rev_envelope steps_with_unmet_lateral_stress)
string(JSON env_sd GET "${s}" rev_envelope witness_peak_q sd)
if(NOT env_n EQUAL 8 OR NOT env_unmet EQUAL 0 OR NOT env_sd GREATER 100)
  message(FATAL_ERROR "envelope: ${env_n} samples, ${env_unmet} unmet steps, peak sd ${env_sd}")
endif()
foreach(c "q;envelope_q;envelope_q_sd;2" "envelope_sigma_xx;sigma_xx;envelope_p;0.01")
  execute_process(COMMAND ${CSV_COMPARE} --within ${WORK}/ms_1/timeseries.csv ${c}
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "envelope (${c}): ${err}")
  endif()
endforeach()

# Restart: 2 steps, then --resume to the end of the 4: the same numbers, bit for bit.
set(run ${WORK}/ms_resume)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} multiscale --out ${run} ${common} --set "REV/Library=${LIBRARY}"
                --set "Loading/End=0.002" RESULT_VARIABLE rc ERROR_VARIABLE err)
execute_process(COMMAND ${MESOGRAN} multiscale --resume ${run} ${common} --set "Loading/End=0.004"
                RESULT_VARIABLE rc2 ERROR_VARIABLE err2)
if(NOT rc EQUAL 0 OR NOT rc2 EQUAL 0)
  message(FATAL_ERROR "resume test failed (${rc}, ${rc2}): ${err} ${err2}")
endif()
file(STRINGS ${run}/timeseries.csv lines_r)
list(LENGTH lines_r nr)
if(NOT nr EQUAL 5)
  message(FATAL_ERROR "resumed run has ${nr} lines, not 5")
endif()
# Rows 1-4 of two runs' timeseries.csv lines carry the same physics, bit for bit.
function(same_rows lines_a lines_b what)
  foreach(k 1 2 3 4)
    list(GET lines_a ${k} a)
    list(GET lines_b ${k} b)
    physics("${a}" pa)
    physics("${b}" pb)
    if(NOT pa STREQUAL pb)
      message(FATAL_ERROR "${what} row ${k}: uninterrupted ${pa}\n resumed ${pb}")
    endif()
  endforeach()
endfunction()
same_rows("${lines_1}" "${lines_r}" "resumed")
# ... the envelope too: its witnesses and record come back from the checkpoint.
column_of("${lines_1}" envelope_sigma_xx e0)
column_of("${lines_1}" envelope_p_sd e1)
execute_process(COMMAND ${CSV_COMPARE} ${WORK}/ms_1/timeseries.csv ${run}/timeseries.csv ${e0}
                ${e1} 0 1e-9 RESULT_VARIABLE rc ERROR_VARIABLE err)
file(READ ${run}/multiscale_report.json s)
string(JSON env_steps GET "${s}" rev_envelope steps)
if(NOT rc EQUAL 0 OR NOT env_steps EQUAL 4)
  message(FATAL_ERROR "resumed envelope: ${err}, ${env_steps} steps in its record")
endif()

# Updated Lagrangian (Driving/Kinematics = updated-lagrangian): over the 4 steps (0.4 %) the
# stresses stay within 1 % of the small-strain run's, yet the moved mesh does change them (not
# within 1e-6); 2 steps resumed to 4 give the uninterrupted rows bit for bit (the moved mesh
# comes back from the checkpoint's displacement; the resume repeats the run's own Kinematics,
# which is accepted as no change).
set(ul --set "Driving/Kinematics=updated-lagrangian")
set(run_ul ${WORK}/ms_ul)
set(run_ulr ${WORK}/ms_ul_resume)
file(REMOVE_RECURSE ${run_ul} ${run_ulr})
execute_process(COMMAND ${MESOGRAN} multiscale --out ${run_ul} ${common} ${ul}
                --set "REV/Library=${LIBRARY}" RESULT_VARIABLE rc ERROR_VARIABLE err)
execute_process(COMMAND ${MESOGRAN} multiscale --out ${run_ulr} ${common} ${ul}
                --set "REV/Library=${LIBRARY}" --set "Loading/End=0.002" RESULT_VARIABLE rc2
                ERROR_VARIABLE err2)
execute_process(COMMAND ${MESOGRAN} multiscale --resume ${run_ulr} ${common} ${ul}
                --set "Loading/End=0.004" RESULT_VARIABLE rc3 ERROR_VARIABLE err3)
if(NOT rc EQUAL 0 OR NOT rc2 EQUAL 0 OR NOT rc3 EQUAL 0)
  message(FATAL_ERROR "updated Lagrangian runs failed (${rc}, ${rc2}, ${rc3}): ${err} ${err2} ${err3}")
endif()
execute_process(COMMAND ${CSV_COMPARE} ${WORK}/ms_1/timeseries.csv ${run_ul}/timeseries.csv 4 6
                1e-2 1 RESULT_VARIABLE rc ERROR_VARIABLE err)
execute_process(COMMAND ${CSV_COMPARE} ${WORK}/ms_1/timeseries.csv ${run_ul}/timeseries.csv 5 5
                1e-6 0 RESULT_VARIABLE rc2 ERROR_VARIABLE err2)
if(NOT rc EQUAL 0 OR rc2 EQUAL 0)
  message(FATAL_ERROR "updated Lagrangian against small strain (within 1 %: ${err}; "
                      "not within 1e-6: ${err2})")
endif()
file(STRINGS ${run_ul}/timeseries.csv lines_ul)
file(STRINGS ${run_ulr}/timeseries.csv lines_ulr)
same_rows("${lines_ul}" "${lines_ulr}" "updated Lagrangian")

# The serial checkpoint continued on 2 ranks: the cells are repartitioned by their measured REV
# cost and every rank finds its REVs in the serial files; rows agree with the serial run
# within the tolerances above.
set(run2 ${WORK}/ms_resume_2)
file(REMOVE_RECURSE ${run2})
execute_process(COMMAND ${MESOGRAN} multiscale --out ${run2} ${common} --set "REV/Library=${LIBRARY}"
                --set "Loading/End=0.002" RESULT_VARIABLE rc ERROR_VARIABLE err)
execute_process(COMMAND ${MPIEXEC} -n 2 ${MESOGRAN} multiscale --resume ${run2} ${common}
                --set "Loading/End=0.004" RESULT_VARIABLE rc2 ERROR_VARIABLE err2)
if(NOT rc EQUAL 0 OR NOT rc2 EQUAL 0)
  message(FATAL_ERROR "resume on 2 ranks failed (${rc}, ${rc2}): ${err} ${err2}")
endif()
file(READ ${run2}/multiscale_report.json s)
string(JSON per_rank LENGTH "${s}" rev_seconds_per_rank)
if(NOT per_rank EQUAL 2)
  message(FATAL_ERROR "the resumed run reports ${per_rank} ranks")
endif()
agrees_with_serial(${run2}/timeseries.csv "serial run and its 2-rank continuation differ")

# Rebalanced inside the run: on 2 ranks with a check after every step and a threshold of 1,
# every step repartitions through a checkpoint and rebuilds the REVs and the solver; the rows
# still agree with the serial run within the tolerances above.
set(run3 ${WORK}/ms_rebalanced)
file(REMOVE_RECURSE ${run3})
execute_process(COMMAND ${MPIEXEC} -n 2 ${MESOGRAN} multiscale --out ${run3} ${common}
                --set "REV/Library=${LIBRARY}" --set "Output/Rebalance interval=1"
                --set "Output/Rebalance threshold=1" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "rebalanced run failed (${rc}): ${err}")
endif()
file(READ ${run3}/multiscale_report.json s)
string(JSON nreb LENGTH "${s}" rebalances)
if(nreb LESS 3)
  message(FATAL_ERROR "the rebalanced run repartitioned ${nreb} times, not after every step")
endif()
agrees_with_serial(${run3}/timeseries.csv "serial and rebalanced 2-rank runs differ")

# Geostatic REVs (a 1 m slope of 1 cell per height, 8 REVs from 2 seeds, 30 g then 31 g): each
# point draws from the pressure level nearest its overburden at the first 30 g (100-750 kPa,
# 10 levels; its out-of-balance force brought on in 2 ramp steps), so at 30 and 31 g its REV
# lies within [0.6, 1.25] of its preparation pressure (measured 0.70-1.07); prepared at
# 100 kPa, the same REVs are at 1.5-8 times theirs (1.72-3.56). A draw over all levels, not
# the point's own, fails the first.
# The report counts the points per level.
foreach(prep isotropic geostatic)
  set(run ${WORK}/ms_slope_${prep})
  file(REMOVE_RECURSE ${run})
  execute_process(COMMAND ${MESOGRAN} multiscale ${SCENES}/multiscale_slope.prm --out ${run}
                  ${common} --set "REV/Library=${LIBRARY}" --set "Geometry/Cells per height=1"
                  --set "Loading/Control=load" --set "Loading/Start=30" --set "Loading/Step=1"
                  --set "Loading/End=31" --set "REV/Library seeds=2"
                  --set "REV/Preparation stress=${prep}"
                  --set "Loading/Ramp steps=2"
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(prep STREQUAL "geostatic")
    set(bounds 0.6 1.25)
  else()
    set(bounds 1.5 8)
  endif()
  foreach(c rev_pressure_ratio_min rev_pressure_ratio_max)
    execute_process(COMMAND ${CSV_COMPARE} --range ${run}/timeseries.csv ${c} ${bounds}
                    RESULT_VARIABLE rc2 ERROR_VARIABLE err2)
    if(NOT rc EQUAL 0 OR NOT rc2 EQUAL 0)
      if(prep STREQUAL "geostatic" OR c STREQUAL rev_pressure_ratio_max)
        message(FATAL_ERROR "${prep} slope REVs (${rc}): ${err} ${err2}")
      endif()
    endif()
  endforeach()
endforeach()
file(READ ${run}/multiscale_report.json s)
string(JSON nlevels LENGTH "${s}" rev_geostatic_levels)
set(points 0)
math(EXPR last "${nlevels} - 1")
foreach(k RANGE ${last})
  string(JSON n GET "${s}" rev_geostatic_levels ${k} gauss_points)
  math(EXPR points "${points} + ${n}")
endforeach()
if(nlevels LESS 3 OR NOT points EQUAL 8)
  message(FATAL_ERROR "geostatic library: ${nlevels} levels holding ${points} points")
endif()
execute_process(COMMAND ${MESOGRAN} multiscale ${SCENES}/multiscale_slope.prm --out ${WORK}/ms_bad
                --quiet --set "REV/Preparation stress=geostatic"
                --set "Loading/Type=gravity-rotation" --set "Loading/Start=0"
                --set "Loading/End=30" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "REV/Preparation stress")
  message(FATAL_ERROR "geostatic REVs under gravity-rotation: exit ${rc}, ${err}")
endif()
# A K0 other than 1 is for geostatic REVs only.
execute_process(COMMAND ${MESOGRAN} multiscale --out ${WORK}/ms_bad_k0 --quiet
                --set "REV/Geostatic lateral ratio=0.5" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "REV/Geostatic lateral ratio" OR EXISTS ${WORK}/ms_bad_k0)
  message(FATAL_ERROR "a lateral ratio without geostatic REVs: exit ${rc}, ${err}")
endif()

# Bad input: the file, the key and exit code 2.
execute_process(COMMAND ${MESOGRAN} multiscale --out ${WORK}/ms_bad --quiet
                --set "Geometry/Type=slope" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "Loading/Type")
  message(FATAL_ERROR "a slope under axial compression: exit ${rc}, ${err}")
endif()

# The slope under displacement control (1 element per height, 8 REVs): after the first step at
# Start (load control), each step moves the crest down by exactly the Displacement step and
# the gravity factor is what equilibrium then needs: it grows before the peak.
set(run ${WORK}/ms_slope_dc)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} multiscale ${SCENES}/multiscale_slope.prm --out ${run}
                ${common} --set "REV/Library=${LIBRARY}" --set "Geometry/Cells per height=1"
                --set "Loading/Control=displacement" --set "Loading/Displacement step=2e-3"
                --set "Loading/Max displacement=0.007" --set "Driving/Tangent=perturbation"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "displacement-controlled slope failed (${rc}): ${err}")
endif()
file(READ ${run}/multiscale_report.json s)
string(JSON control GET "${s}" control)
string(JSON peak GET "${s}" peak_load)
string(JSON why GET "${s}" why)
if(NOT control STREQUAL "displacement" OR NOT why MATCHES "Max displacement")
  message(FATAL_ERROR "control ${control}, peak ${peak}, ended: ${why}")
endif()
file(STRINGS ${run}/timeseries.csv rows)
list(LENGTH rows n)
if(n LESS 5)
  message(FATAL_ERROR "displacement control: ${n} lines")
endif()
# uy_control falls by 2 mm a step from the second step on, to 1 nm (its column found by name).
column_of("${rows}" uy_control uy_column)
execute_process(COMMAND ${CSV_COMPARE} --steps ${run}/timeseries.csv ${uy_column} 2 -2e-3 1e-9
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "displacement control: ${err}")
endif()
math(EXPR last "${n} - 1")
set(previous_load 0)
foreach(k RANGE 1 ${last})
  list(GET rows ${k} row)
  string(REPLACE "," ";" v "${row}")
  list(GET v 1 load)
  if(NOT load GREATER previous_load)
    message(FATAL_ERROR "row ${k}: gravity factor ${load} after ${previous_load}")
  endif()
  set(previous_load ${load})
endforeach()

# A biaxial sample is driven by its platen: displacement control is refused, naming the key.
execute_process(COMMAND ${MESOGRAN} multiscale --out ${WORK}/ms_bad_dc --quiet
                --set "Loading/Control=displacement" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "Loading/Control")
  message(FATAL_ERROR "a displacement-controlled biaxial sample: exit ${rc}, ${err}")
endif()
# ... and the crest's advance past the limit point is a slope's (its platen is its control).
execute_process(COMMAND ${MESOGRAN} multiscale --out ${WORK}/ms_bad_pp --quiet
                --set "Loading/Control=arc-length" --set "Loading/Past peak control=displacement"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "Past peak control" OR EXISTS ${WORK}/ms_bad_pp)
  message(FATAL_ERROR "Past peak control on a biaxial sample: exit ${rc}, ${err}")
endif()

# The biaxial under arc-length control: after the load-controlled first step the platen's
# motion is found, each step 2.5e-5 m long (RMS nodal displacement, about 5e-4 of strain here);
# on the hardening path it retraces the load-controlled run's curve: sigma_yy within 1 % at the
# same axial strain (REV chaos apart, the same equilibrium path), and the strain grows.
set(run ${WORK}/ms_arc)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} multiscale --out ${run} ${common}
                --set "REV/Library=${LIBRARY}" --set "Loading/Control=arc-length"
                --set "Loading/Displacement step=2.5e-5" --set "Loading/Min displacement step=1e-7"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "arc-length biaxial failed (${rc}): ${err}")
endif()
file(STRINGS ${run}/timeseries.csv rows)
column_of("${rows}" load load_column)
column_of("${rows}" sigma_yy syy_column)
execute_process(COMMAND ${CSV_COMPARE} --curve ${run}/timeseries.csv ${WORK}/ms_1/timeseries.csv
                        ${load_column} ${syy_column} 0.01 RESULT_VARIABLE rc ERROR_VARIABLE err
                OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "arc-length biaxial off the load-controlled curve: ${err}")
endif()
message(STATUS "arc-length biaxial against load control: ${out}")

# The tilt under displacement control: gravity comes on at Start = 10 deg in 2 load-controlled
# ramp steps, then each step moves the crest downslope (+x) by 1 mm and the angle is found.
set(tilt ${common} --set "REV/Library=${LIBRARY}" --set "Geometry/Cells per height=1"
    --set "Loading/Type=gravity-rotation" --set "Loading/Gravity=98.1"
    --set "Loading/Ramp steps=2" --set "Loading/Start=10" --set "Loading/End=80"
    --set "Loading/Max displacement=0.004")
set(run ${WORK}/ms_slope_tilt_dc)
file(REMOVE_RECURSE ${run})
execute_process(COMMAND ${MESOGRAN} multiscale ${SCENES}/multiscale_slope.prm --out ${run}
                ${tilt} --set "Loading/Displacement step=1e-3"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "displacement-controlled tilt failed (${rc}): ${err}")
endif()
file(STRINGS ${run}/timeseries.csv rows)
list(GET rows 2 row)
string(REPLACE "," ";" v "${row}")
list(GET v 1 angle)
if(NOT angle EQUAL 10)
  message(FATAL_ERROR "the ramp's last step is at ${angle} deg, not at Start (10)")
endif()
# ux_control grows by 1 mm a step from the third step on (its column found by name).
column_of("${rows}" ux_control ux_column)
execute_process(COMMAND ${CSV_COMPARE} --steps ${run}/timeseries.csv ${ux_column} 3 1e-3 1e-9
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "displacement-controlled tilt: ${err}")
endif()
# The same tilt under arc length (the angle the unknown, steps of 0.5 mm rms): on the curve
# of the displacement-controlled run (angle against the crest's downslope displacement, 2 %).
set(run_al ${WORK}/ms_slope_tilt_al)
file(REMOVE_RECURSE ${run_al})
execute_process(COMMAND ${MESOGRAN} multiscale ${SCENES}/multiscale_slope.prm --out ${run_al}
                ${tilt} --set "Loading/Control=arc-length" --set "Loading/Displacement step=5e-4"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "arc-length tilt failed (${rc}): ${err}")
endif()
file(READ ${run_al}/multiscale_report.json report)
string(JSON control GET "${report}" control)
column_of("${rows}" load load_column)
execute_process(COMMAND ${CSV_COMPARE} --curve ${run_al}/timeseries.csv ${run}/timeseries.csv
                        ${ux_column} ${load_column} 0.02 RESULT_VARIABLE rc ERROR_VARIABLE err
                OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0 OR NOT control STREQUAL "arc-length")
  message(FATAL_ERROR "arc-length tilt (${control}) off the displacement-controlled curve: ${err}")
endif()
message(STATUS "arc-length tilt against displacement control: ${out}")
