# `mesogran localisation`: bad input exits 2 with the reason and creates no folder; a used
# folder is refused; a small run writes its fields, its JSON and "completed".
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
set(failures "")

include(${CMAKE_CURRENT_LIST_DIR}/cli_expect.cmake)

function(expect_refusal name pattern)
  expect_refused(${name} 2 "${pattern}" ${WORK}/out_${name}
                 ${MESOGRAN} localisation ${ARGN} --fields ${WORK}/out_${name})
  set(failures "${failures}" PARENT_SCOPE)
endfunction()

expect_refusal(cells "whole number of cells" --cells 3 --height 1.9)
expect_refusal(softening "softening modulus too large" --softening 1e9)
expect_refusal(residual "residual cohesion" --residual-cohesion 1e6)
expect_refusal(weak "needs a softening modulus" --softening 0)
expect_refusal(modulus "modulus must be >= 0" --moduli -1)
expect_refusal(path "path: .*not in" --path riks)
expect_refusal(switch "switch slope" --path dissipation --switch-slope 1.5)
# REVs as the law (--rev-scene): a scene of the study's geometry, its entries checked, no
# dissipation control (REV states give no plastic work); the slope raises gravity.
set(gz ${SCENES}/multiscale_biaxial_guo_zhao.prm)
expect_refusal(rev_set "--rev-set needs --rev-scene" --rev-set "REV/Seed=2")
expect_refusal(rev_slope "needs a biaxial scene" --rev-scene ${SCENES}/multiscale_slope.prm)
expect_refusal(rev_key "Nonsense" --rev-scene ${gz} --rev-set "REV/Nonsense=1")
expect_refusal(rev_dissipation "plastic work" --rev-scene ${gz} --path dissipation)
expect_refusal(rev_ul "small strain" --rev-scene ${gz}
               --rev-set "Driving/Kinematics=updated-lagrangian")
expect_refusal(rev_biaxial "needs a slope scene" --geometry slope --rev-scene ${gz})
expect_refusal(rev_rotation "raises gravity" --geometry slope
               --rev-scene ${SCENES}/multiscale_slope.prm --rev-set "Loading/Type=gravity-rotation"
               --rev-set "Loading/End=40")
expect_refusal(rev_stabilisation "second-gradient solid only" --geometry slope
               --rev-scene ${SCENES}/multiscale_slope.prm --rev-set "Solver/Stabilisation=100"
               --moduli 0)
expect_refusal(rev_stabilisation_biaxial "the biaxial has no body load" --rev-scene ${gz}
               --rev-set "Solver/Stabilisation=100" --moduli 40)
expect_refusal(rev_step "Loading/Step" --geometry slope --rev-scene ${SCENES}/multiscale_slope.prm
               --rev-set "Loading/Step=0")

# A small run: a coarse mesh of the classical solid, a few steps past the peak, dissipation-
# controlled from near the peak on.
execute_process(COMMAND ${MESOGRAN} localisation --cells 4 --moduli 0 --steps 16
                        --axial-strain 0.016 --path dissipation --fields ${WORK}/run
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  set(failures "${failures}\nrun: exit code ${rc}: ${err}")
else()
  file(READ ${WORK}/run/status status)
  if(NOT status MATCHES "^completed")
    set(failures "${failures}\nrun: status '${status}'")
  endif()
  foreach(f classical_4.csv study.json)
    if(NOT EXISTS ${WORK}/run/${f})
      set(failures "${failures}\nrun: ${f} missing")
    endif()
  endforeach()
  string(JSON peak GET "${out}" runs 0 peak_stress_Pa)
  if(NOT peak GREATER 300000)
    set(failures "${failures}\nrun: peak ${peak} Pa")
  endif()
  # The band read across itself as well as by rows (its width -1 where it finds none).
  string(JSON across ERROR_VARIABLE missing GET "${out}" runs 0 band_across width_m)
  if(missing OR NOT across MATCHES "^-?[0-9.e+-]+$")
    set(failures "${failures}\nrun: no band_across width (${missing})")
  endif()
  string(JSON accepted LENGTH "${out}" runs 0 step_residual)
  string(JSON shares LENGTH "${out}" runs 0 step_stabilisation_share)
  string(JSON points LENGTH "${out}" runs 0 strain)
  math(EXPR steps "${points} - 1")
  if(NOT accepted EQUAL steps OR NOT shares EQUAL steps)
    set(failures "${failures}\nrun: ${accepted} acceptance and ${shares} share entries for ${steps} steps")
  endif()
  string(JSON switched GET "${out}" runs 0 first_controlled_step)
  if(NOT switched GREATER 0)
    set(failures "${failures}\nrun: dissipation control never started")
  endif()
endif()
# The REV slope in the second-gradient solid, small (1 cell per height, 2 seeds of 100 grains):
# the held imbalance taken off in 4 steps at Start, the load-controlled Step, then arc length
# to the step limit; the solution carries its weight and the surface's confinement; W2 and the
# REVs' kinetic energy recorded step by step.
execute_process(COMMAND ${CMAKE_COMMAND} -E env MESOGRAN_REV_LIBRARY=${WORK}/revlib
                        ${MESOGRAN} localisation --geometry slope
                        --rev-scene ${SCENES}/multiscale_slope.prm
                        --rev-set "REV/Number of grains=100" --rev-set "REV/Library seeds=2"
                        --rev-set "Driving/Tangent=contact" --rev-set "Solver/Noise floor factor=2"
                        --rev-set "Solver/Correction tolerance=1e-2"
                        --rev-set "Solver/Max iterations=30" --rev-set "Loading/Ramp steps=4"
                        --cells 1 --moduli 100 --max-steps 7 --fields ${WORK}/rev_slope
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(NOT rc EQUAL 0)
  set(failures "${failures}\nrev slope: exit code ${rc}: ${err}")
else()
  file(READ ${WORK}/rev_slope/status status)
  if(NOT status MATCHES "^completed")
    set(failures "${failures}\nrev slope: status '${status}'")
  endif()
  string(JSON stopped GET "${out}" runs 0 stopped)
  string(JSON steps LENGTH "${out}" runs 0 gravity_factor)
  string(JSON first GET "${out}" runs 0 gravity_factor 0)
  string(JSON ramped GET "${out}" runs 0 gravity_factor 3)
  string(JSON loaded GET "${out}" runs 0 gravity_factor 4)
  string(JSON misfit GET "${out}" runs 0 vertical_equilibrium_misfit)
  string(JSON meso LENGTH "${out}" runs 0 meso_w2_min_normalised)
  string(JSON kinetic LENGTH "${out}" runs 0 kinetic_mean_J)
  string(JSON surcharge GET "${out}" setup surcharge_Pa)
  string(JSON outside GET "${out}" runs 0 rev_pressure_at_end outside)
  string(JSON accepted LENGTH "${out}" runs 0 step_accepted_at_noise_floor)
  string(JSON residuals LENGTH "${out}" runs 0 step_residual)
  string(JSON largest GET "${out}" runs 0 largest_gravity_factor)
  string(JSON last GET "${out}" runs 0 gravity_factor 6)
  if(NOT stopped MATCHES "step limit" OR NOT steps EQUAL 7 OR NOT first EQUAL 5
     OR NOT ramped EQUAL 5 OR NOT loaded EQUAL 10)
    set(failures "${failures}\nrev slope: ${steps} steps (${first}, ${ramped}, ${loaded} g), stopped '${stopped}'")
  endif()
  if(NOT misfit LESS 1e-2 OR NOT meso EQUAL 7 OR NOT kinetic EQUAL 7 OR NOT surcharge EQUAL 100000
     OR outside STREQUAL "" OR NOT accepted EQUAL 7 OR NOT residuals EQUAL 7
     OR largest LESS loaded OR largest LESS last)
    set(failures "${failures}\nrev slope: misfit ${misfit}, ${meso} meso W2, ${kinetic} kinetic, ${accepted} acceptance and ${residuals} residual entries, largest ${largest} g, surcharge ${surcharge}")
  endif()
endif()

# The same folder again: refused, its files kept.
execute_process(COMMAND ${MESOGRAN} localisation --cells 4 --moduli 0 --steps 2 --fields ${WORK}/run
                RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_VARIABLE out)
if(NOT rc EQUAL 2 OR NOT EXISTS ${WORK}/run/classical_4.csv)
  set(failures "${failures}\nreuse: exit ${rc}, the folder's files must be kept: ${err}")
endif()

if(failures)
  message(FATAL_ERROR "localisation command:${failures}")
endif()
