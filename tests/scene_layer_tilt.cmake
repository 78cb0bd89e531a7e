# Infinite slope (scenes/layer_tilt.prm): the cohesionless periodic layer collapses at a
# slope angle within 0.5 deg of its friction angle (30 deg), on one and on two MPI ranks
# (Drucker-Prager, associated). With the Mohr-Coulomb law it fails where
# tan(theta) = sin(phi) cos(psi) / (1 - sin(phi) sin(psi)) (Davis 1968): 30 deg for psi = 30,
# 26.565 deg for psi = 0.

# Runs the layer (extra arguments: the command's prefix and --set options) into WORK/name and
# checks that it collapses at an angle in [lo, hi].
function(collapse name lo hi)
  set(run ${WORK}/${name})
  file(REMOVE_RECURSE ${run})
  cmake_parse_arguments(A "" "" "PREFIX;SETS" ${ARGN})
  execute_process(COMMAND ${A_PREFIX} ${MESOGRAN} slope ${SCENES}/layer_tilt.prm --quiet
                  --out ${run} --set "Output/Plots=false" ${A_SETS}
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name} failed (${rc}): ${err}")
  endif()
  file(READ ${run}/slope_summary.json s)
  string(JSON angle GET "${s}" last_converged_load)
  string(JSON limit GET "${s}" limit_reached)
  if(NOT limit OR angle LESS lo OR angle GREATER hi)
    message(FATAL_ERROR "${name}: collapse at ${angle} deg (limit ${limit}), not in [${lo}, ${hi}]")
  endif()
  message(STATUS "${name}: collapse at ${angle} deg")
endfunction()

collapse(layer_1_rank 29.5 30.5)
collapse(layer_2_ranks 29.5 30.5 PREFIX ${MPIEXEC} -n 2)
collapse(layer_mohr_coulomb_psi30 29.5 30.5 SETS --set "Material/Law=mohr-coulomb")
collapse(layer_mohr_coulomb_psi0 26.4 26.7 SETS --set "Material/Law=mohr-coulomb"
         --set "Material/Dilatancy angle=0")
